"""The whole loop on loopback, as `make demo` runs it (simulator, agent and daemon as processes).

Without replanning the default scenario's vehicle reaches its waypoints and fails short of base;
with replanning it lands at base with margin, flying the mission the daemon uploaded (the agent
resumes only after its download matched the count and CRC32 the daemon reported).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.integration, pytest.mark.timeout(240)]


def test_replanning_brings_the_vehicle_home_where_flying_on_fails(tmp_path: Path) -> None:
    """gcs demo at 40x: failed short of base without, landed at base with margin with."""
    gcs = Path(sys.executable).with_name("gcs")
    res = subprocess.run([str(gcs), "demo", "--speedup", "40", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=220, stdin=subprocess.DEVNULL,
                         env={**os.environ, "MAVLINK20": "1", "MPLBACKEND": "Agg"})
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    doc = json.loads((tmp_path / "demo.json").read_text())
    without, with_ = doc["runs"]
    assert not without["replanning"] and without["outcome"] == "failed"
    assert len(without["waypoints_reached"]) == 12
    assert with_["replanning"] and with_["outcome"] == "landed_at_base", (
        {k: v for k, v in with_.items() if k != "track"},
        (tmp_path / "logs" / "onboard_agent.log").read_text()[-3000:])
    assert with_["margin_s"] > 60.0
    assert with_["replan_latency_s"] is not None and with_["replan_latency_s"] < 2.5
    agent_log = (tmp_path / "logs" / "onboard_agent.log").read_text()
    assert "reason='mission verified'" in agent_log
    assert doc["planned_waypoints"] and (tmp_path / "figure4.png").stat().st_size > 10_000
