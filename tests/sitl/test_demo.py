"""`gcs demo --sitl ardupilot|px4`: the replanning loop beside a SITL autopilot, both flights.

The command is run as the docs give it (docs/sitl.md); its JSON is checked against what the
autopilot reported. The fault is the scenario's series cell loss, injected through the
autopilot's own parameters (ArduPilot's SIM_BATT_VOLTAGE; PX4's BAT1_N_CELLS with its battery
simulator's drain and cell line).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.sitl, pytest.mark.integration, pytest.mark.timeout(2400)]

BIN = Path(sys.executable).parent
# The binary's variable, what it is, and the speed-up the docs give.
AUTOPILOTS = {
    "ardupilot": ("ARDUPILOT_SITL", "ArduCopter's SITL binary", "5"),
    "px4": ("PX4_SITL", "PX4's SITL binary (build/px4_sitl_default/bin/px4)", "3"),
}


@pytest.mark.parametrize("autopilot", sorted(AUTOPILOTS))
def test_with_replanning_the_vehicle_lands_at_base_having_replanned(
        autopilot: str, tmp_path: Path) -> None:
    variable, what, speedup = AUTOPILOTS[autopilot]
    if not os.environ.get(variable):
        pytest.skip(f"{variable} is not set: the path of {what}")
    out = tmp_path / "demo"
    res = subprocess.run([str(BIN / "gcs"), "demo", "--sitl", autopilot, "--speedup", speedup,
                          "--out", str(out), "--json", str(out / "demo.json")],
                         capture_output=True, text=True, timeout=2300, stdin=subprocess.DEVNULL)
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
