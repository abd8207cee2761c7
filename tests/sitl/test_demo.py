"""`gcs demo --sitl ardupilot`: the replanning loop beside ArduCopter SITL, both flights.

The command is run as the docs give it (docs/sitl.md); its JSON is checked against what the
autopilot reported. The fault is the scenario's, injected through ArduPilot's SIM_BATT_VOLTAGE.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.sitl, pytest.mark.integration, pytest.mark.timeout(1500)]

BIN = Path(sys.executable).parent


def test_with_replanning_the_vehicle_lands_at_base_having_replanned(tmp_path: Path) -> None:
    if not os.environ.get("ARDUPILOT_SITL"):
        pytest.skip("ARDUPILOT_SITL is not set: the path of ArduCopter's SITL binary")
    out = tmp_path / "demo"
    res = subprocess.run([str(BIN / "gcs"), "demo", "--sitl", "ardupilot", "--speedup", "5",
                          "--out", str(out), "--json", str(out / "demo.json")],
                         capture_output=True, text=True, timeout=1400, stdin=subprocess.DEVNULL)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    without, with_ = json.loads((out / "demo.json").read_text())["runs"]
    print(json.dumps([{k: v for k, v in r.items() if k != "autopilot_texts"}
                      for r in (without, with_)], indent=1))
    assert not without["replanning"] and with_["replanning"]
    assert with_["outcome"] == "landed_at_base" and with_["margin_s"] > 0
    assert with_["replans"] >= 1 and with_["replan_latency_s"] is not None
    assert any("Resume: new plan" in t for t in with_["autopilot_texts"])
    # Without a GCS the agent holds, waits and returns: the mission is cut short.
    assert without["requests"] >= 1
    assert any("RTL" in t for t in without["autopilot_texts"])
    assert len(without["waypoints_reached"]) < len(with_["waypoints_reached"])
