"""A real consumer: MAVSDK-Python's QGroundControl importer accepts our .plan, item for item.

The importer needs a connected system, so the test connects MAVSDK to the simulator on loopback.
"""

from __future__ import annotations

import asyncio
import math
from pathlib import Path
from typing import Any

import pytest

from missions.commands import MavCmd, MissionType
from missions.formats import Format, dumps, read_file
from missions.items import Flavour, mission_to_rows
from missions.scenario import Scenario

mavsdk = pytest.importorskip("mavsdk.asyncio")
from mavsdk.asyncio.plugins import mission_raw  # noqa: E402

pytestmark = pytest.mark.integration
SAMPLE = Path(__file__).resolve().parents[2] / "data" / "missions" / "sample.plan"


def _same(a: float, b: float, tol: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= tol


async def _import(port: int, path: Path) -> Any:
    sdk = mavsdk.Mavsdk(mavsdk.Configuration.create_with_component_type(
        mavsdk.ComponentType.GROUND_STATION))
    await sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
    system = await sdk.first_autopilot(timeout_s=5.0)
    assert system is not None
    return await mission_raw.MissionRawAsync(system).import_qgroundcontrol_mission(str(path))


def test_mavsdk_imports_our_plan_with_the_same_items(tmp_path: Path,
                                                     default_scenario: Scenario) -> None:
    """Our .plan, re-written by our writer, imports into MAVSDK with our rows' every field."""
    from mavlink_sim.config import SimConfig
    from tests.mavlink_sim.live import SimThread, free_udp_port

    doc = read_file(SAMPLE)
    ours = tmp_path / "ours.plan"
    ours.write_text(dumps(doc, Format.PLAN))
    expected = mission_to_rows(read_file(ours).mission, Flavour.PX4)
    port = free_udp_port()
    config = SimConfig(scenario=default_scenario, speedup=1.0, autostart=False, gcs_port=port,
                       companion_port=free_udp_port())
    with SimThread(config):
        data = asyncio.run(asyncio.wait_for(_import(port, ours), 20.0))
    items = list(data.mission_items)
    assert len(items) == len(expected)
    for got, want in zip(items, expected):
        assert (got.seq, got.frame, got.command) == (want.seq, want.frame, want.command)
        assert got.autocontinue == want.autocontinue
        for k in ("param1", "param2", "param3", "param4"):
            if k == "param1" and want.command == MavCmd.DO_JUMP:
                # MAVSDK passes the .plan's doJumpId through; a PX4 seq is one less (the
                # planned home is not an item), which is what we upload.
                assert got.param1 == want.param1 + 1
                continue
            assert _same(getattr(got, k), getattr(want, k), 1e-5), (want.seq, k)
        assert abs(got.x - want.x) <= 1 and abs(got.y - want.y) <= 1, want.seq
        assert _same(got.z, want.z, 1e-3)
        assert got.mission_type == MissionType.MISSION
    assert any(i.command == MavCmd.DO_JUMP for i in expected)
    assert (len(data.rally_items) > 0) == (len(doc.rally) > 0)
