"""The agent against the real simulator (``mavlink-sim run`` as a subprocess) on 127.0.0.1.

Each flight starts shortly before its fault (``--start-at``) at ``--speedup`` 10-20; the
vehicle clock drops to real time while it holds, so the plan timeout is set to 3 s of vehicle
time. The test plays the GCS with pymavlink on the simulator's GCS port; the driver is the
hardening one (tests/hardening/flight.py) with ``key=None``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from missions.items import Flavour, ItemRow, rows_crc32
from missions.loader import load_scenario
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.mission_client import UploadClient
from missions.mavlink.replan import ReplanState
from missions.mavlink.transfer import Succeeded
from missions.scenario import FaultType
from onboard.link.modes import Autopilot, Mode, decode_mode
from onboard.policy import ActionKind
from tests.hardening.flight import PLAN_TIMEOUT_S, Flight, GcsPlay
from tests.hardening.flight import fly as hardening_fly
from tests.hardening.procs import processes
from tests.onboard.integration.wire import DATA

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

MISSION_MESSAGES = {"MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"}


def fly(tmp: Path, scenario: str, *, start_at_s: float, speedup: float,
        done: Callable[[Flight], bool], answer: GcsPlay | None = None,
        wall_limit_s: float = 25.0,
        gcs_ids: tuple[int, int] = (GCS_SYSTEM_ID, GCS_COMPONENT_ID)) -> Flight:
    """The hardening driver (tests/hardening/flight.py), unsigned."""
    with processes(tmp) as procs:
        return hardening_fly(procs, tmp, done=done, answer=answer, key=None, scenario=scenario,
                             start_at_s=start_at_s, speedup=speedup, wall_limit_s=wall_limit_s,
                             gcs_ids=gcs_ids)


def _returned(flight: Flight) -> bool:
    return flight.has("mode_set", detail="RTL") and Mode.RTL in flight.modes_seen()


FAULTS = {
    FaultType.CELL_LOSS: ("default", 195.0, 10.0),
    FaultType.PARASITIC_LOAD: (str(DATA / "parasitic_load.yaml"), 85.0, 20.0),
    FaultType.SPEED_LOSS: (str(DATA / "speed_loss.yaml"), 470.0, 20.0),
}


@pytest.mark.parametrize("kind", list(FAULTS), ids=[k.value for k in FAULTS])
def test_fault_is_detected_held_requested_and_without_a_gcs_returned(kind: FaultType,
                                                                     tmp_path: Path) -> None:
    """Detected within 30 s of vehicle time; HOLD accepted and REPLAN_REQUEST at the GCS within
    1 s (wall) of the decision; nobody answers, so RTL follows the plan timeout."""
    scenario, start_at_s, speedup = FAULTS[kind]
    onset_s = load_scenario(scenario).fault.onset_s  # type: ignore[union-attr]
    flight = fly(tmp_path, scenario, start_at_s=start_at_s, speedup=speedup, done=_returned)
    fault = flight.first("fault")
    assert fault.detail.startswith(kind.value)
    assert 0.0 <= fault.vehicle_s - onset_s <= 30.0
    decision = flight.first("decision", ActionKind.HOLD_AND_REQUEST_REPLAN)
    held = next(e for e in flight.events if e.kind == "mode_set" and e.detail == "HOLD")
    assert held.wall_s - decision.wall_s < 1.0
    arrived, request = next((t, m) for t, m in flight.gcs if m.get_type() == "REPLAN_REQUEST")
    assert arrived - decision.wall_s < 1.0
    assert (request.get_srcSystem(), request.get_srcComponent()) == (1, AGENT_COMPONENT_ID)
    assert request.request_id == decision.request_id
    rtl = flight.first("decision", ActionKind.RTL)
    assert "timeout" in rtl.detail
    assert rtl.vehicle_s - decision.vehicle_s == pytest.approx(PLAN_TIMEOUT_S, abs=1.5)
    # A 3 s hold at speed-up 20 can fall between two 1 Hz heartbeats; the simulator's own
    # STATUSTEXT says the vehicle changed mode.
    assert "Mode HOLD" in _vehicle_texts(flight)


def _vehicle_texts(flight: Flight) -> list[str]:
    return [m.text for _, m in flight.gcs
            if m.get_type() == "STATUSTEXT" and m.get_srcComponent() == 1]


def _replanned(gcs: Any) -> tuple[ItemRow, ...]:
    """Read the vehicle's mission, keep its tail from item 5 on (a stand-in for a plan)."""
    from missions.mavlink.mission_client import DownloadClient

    down = DownloadClient(target_system=1, target_component=1, source_system=gcs.source_system,
                          source_component=gcs.source_component)
    rows = _drive(gcs, down).rows
    return tuple(dataclasses.replace(r, seq=k, current=int(k == 0))
                 for k, r in enumerate(rows[5:]))


def _drive(gcs: Any, machine: Any) -> Succeeded:
    import time

    for m in machine.start(time.monotonic()):
        gcs.mav.send(m)
    while not machine.done:
        msg = gcs.recv_match(type=list(MISSION_MESSAGES | {"MISSION_COUNT", "MISSION_ITEM_INT"}),
                             blocking=True, timeout=0.05)
        now = time.monotonic()
        out = [] if msg is None else machine.on_message(msg, now)
        for m in out + machine.on_tick(now):
            gcs.mav.send(m)
    assert isinstance(machine.result, Succeeded), machine.result
    return machine.result


def _gcs_answer(*, crc_xor: int = 0, id_offset: int = 0) -> GcsPlay:
    def answer(gcs: Any, request: Any, flight: Flight) -> None:
        rows = _replanned(gcs)
        _drive(gcs, UploadClient(rows, target_system=1, target_component=1,
                                 source_system=gcs.source_system,
                                 source_component=gcs.source_component))
        gcs.mav.send(gcs.mav.replan_status_encode(
            1, AGENT_COMPONENT_ID, request.request_id + id_offset, int(ReplanState.UPLOADED),
            len(rows), rows_crc32(rows, Flavour.PX4) ^ crc_xor, 42.0, 0))
    return answer


@pytest.mark.parametrize("answer", [_gcs_answer(crc_xor=0x5A5A), _gcs_answer(id_offset=1)],
                         ids=["crc_mismatch", "other_request_id"])
def test_a_status_that_does_not_match_is_refused_and_rtl_follows(answer: GcsPlay,
                                                                  tmp_path: Path) -> None:
    """UPLOADED whose CRC32 differs from the mission on the vehicle, or that answers another
    request id: the agent does not resume it; it commands RTL at once (before the timeout)."""
    flight = fly(tmp_path, "default", start_at_s=195.0, speedup=10.0, done=_returned,
                 answer=answer)
    assert flight.has("status")
    assert not flight.has("verified") and not flight.has("mode_set", detail="MISSION")
    rtl = flight.first("decision", ActionKind.RTL)
    assert "timeout" not in rtl.detail
    decision = flight.first("decision", ActionKind.HOLD_AND_REQUEST_REPLAN)
    assert rtl.vehicle_s - decision.vehicle_s < PLAN_TIMEOUT_S


@pytest.mark.parametrize("gcs_ids", [(GCS_SYSTEM_ID, GCS_COMPONENT_ID), (254, 200)],
                         ids=["default_gcs", "configured_gcs_254_200"])
def test_a_verified_upload_is_resumed(gcs_ids: tuple[int, int], tmp_path: Path) -> None:
    """The matching UPLOADED: downloaded, checked, seq 0, MISSION mode on the vehicle; also with
    the agent configured for a GCS of another identity, which is the one that answers."""
    def resumed(flight: Flight) -> bool:
        if not flight.has("mode_set", detail="MISSION"):
            return False
        at = next(e.wall_s for e in flight.events if e.kind == "mode_set" and e.detail == "MISSION")
        return any(t > at and m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1
                   and decode_mode(m.custom_mode, Autopilot.PX4) is Mode.MISSION
                   for t, m in flight.gcs)
    flight = fly(tmp_path, "default", start_at_s=195.0, speedup=10.0, done=resumed,
                 answer=_gcs_answer(), gcs_ids=gcs_ids)
    assert flight.has("verified") and not flight.has("decision", ActionKind.RTL)
    assert flight.agent is not None and flight.agent.mission is not None
    currents = [m for _, m in flight.gcs if m.get_type() == "MISSION_CURRENT"]
    assert currents[-1].total == flight.agent.mission.count
