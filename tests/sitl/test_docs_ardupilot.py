"""docs/sitl.md's ArduPilot walkthrough, run as written (paths and 0.0.0.0 localised, see
docs_commands): the vehicle's files, the vehicle, the upload, the agent, the start, the daemon,
the fault by hand and what the docs say to expect after it.

Each step of the section (a ```sh block or an inline command) is one of STEPS, in that order;
the first test checks that on every run, so a command added to the docs without being run here
fails it.
"""

from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path

import pytest

from tests.sitl import docs_commands
from tests.sitl.walk import Walk, kinds, walking

SECTION = "ArduPilot (ArduCopter)"
# (name, what identifies the step), in the docs' order.
STEPS = [
    ("files", r"^gcs sitl-setup ardupilot --scenario default --out /tmp/ap$"),
    ("boot", r"^cd /tmp/ap\n.*arducopter --model \+:frame\.json "),
    ("upload", r"^gcs upload --scenario /tmp/ap/scenario\.yaml --connect tcp:127\.0\.0\.1:5760 "),
    ("agent", (r"^onboard run --connect tcp:127\.0\.0\.1:5762 --scenario /tmp/ap/scenario\.yaml "
               r"--gcs udpout:")),
    ("start", r"^gcs start --connect tcp:127\.0\.0\.1:5760"),
    ("serve", r"^gcs serve --scenario /tmp/ap/scenario\.yaml .*5760 .*14551$"),
    ("fault", r"param_set_send\('SIM_BATT_VOLTAGE', [0-9.]+\)"),
]


def _steps() -> dict[str, str]:
    steps = docs_commands.steps(docs_commands.section(SECTION))
    return dict(zip(kinds(steps, STEPS), steps, strict=True))


def test_the_walkthrough_below_runs_every_ardupilot_step_of_the_docs() -> None:
    steps = docs_commands.steps(docs_commands.section(SECTION))
    assert kinds(steps, STEPS) == [name for name, _ in STEPS]


def test_the_vehicle_starts_where_sitl_setup_says_the_base_is(tmp_path: Path) -> None:
    from gcs.cli import main

    steps = _steps()
    home = re.search(r"--home ([0-9.]+),([0-9.]+),([0-9.]+),0", steps["boot"])
    assert home, steps["boot"]
    setup = main(["sitl-setup", "ardupilot", "--out", str(tmp_path), "--json",
                  str(tmp_path / "setup.json")])
    assert setup == 0
    base = json.loads((tmp_path / "setup.json").read_text())["home"]
    assert abs(float(home.group(1)) - base["lat_deg"]) < 1e-7
    assert abs(float(home.group(2)) - base["lon_deg"]) < 1e-7
    assert abs(float(home.group(3)) - base["alt_m"]) < 0.01


def test_the_fault_by_hand_sets_what_sitl_setup_writes_as_the_fault(tmp_path: Path) -> None:
    from gcs.cli import main

    value = re.search(r"'SIM_BATT_VOLTAGE', ([0-9.]+)", _steps()["fault"])
    assert value
    assert main(["sitl-setup", "ardupilot", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "fault.parm").read_text() == f"SIM_BATT_VOLTAGE {value.group(1)}\n"


def _ardupilot_checkout() -> Path:
    value = os.environ.get("ARDUPILOT_SITL")
    if not value:
        pytest.skip("ARDUPILOT_SITL is not set: the path of ArduCopter's SITL binary "
                    "(build/sitl/bin/arducopter)")
    return Path(value).parents[3]


@pytest.mark.sitl
@pytest.mark.integration
@pytest.mark.timeout(1200)
def test_the_ardupilot_walkthrough_flies_replans_after_the_fault_by_hand(tmp_path: Path) -> None:
    steps = _steps()
    t0 = time.monotonic()
    marks: dict[str, float] = {}
    with walking(Walk(tmp_path, folder_in_docs="/tmp/ap",
                      ardupilot=_ardupilot_checkout())) as w:
        w.bash("files", steps["files"], timeout_s=60)
        w.scratch.mkdir(parents=True, exist_ok=True)
        w.start("arducopter", ["bash", "-c", w.text(steps["boot"])])
        w.wait_for("arducopter", r"Waiting for connection", timeout_s=60)

        # "ArduPilot refuses every upload with MAV_MISSION_NO_SPACE ...: run it again"
        out = w.until_exit_0("upload", steps["upload"], within_s=120)
        crc = re.search(r"(\d+) items uploaded and verified \(crc32 ([0-9a-f]{8}), ardupilot\)",
                        out)
        assert crc and crc.group(1) == "22", out[-2000:]
        marks["uploaded"] = time.monotonic() - t0

        w.start("agent", w.argv(steps["agent"]) + ["--plain"])
        w.wait_for("agent", rf"event=mission items=22 crc32={crc.group(2)}", timeout_s=90)

        w.until_exit_0("start", steps["start"], within_s=150)  # "... run it again"
        marks["started"] = time.monotonic() - t0

        w.start("serve", w.argv(steps["serve"]) + ["--plain"])
        w.wait_for("serve", r"event=serving", timeout_s=120)
        time.sleep(40)  # flying the mission

        echo = w.run("fault", w.argv(steps["fault"]), timeout_s=60)[1]
        assert "param_id : SIM_BATT_VOLTAGE" in echo, echo
        marks["fault"] = time.monotonic() - t0
        w.wait_for("agent", r"event=fault type=", timeout_s=60)
        w.wait_for("agent", r"event=decision action=hold_and_request_replan", timeout_s=30)
        w.wait_for("serve", r"event=replan_status .*state=uploaded", timeout_s=60)
        w.wait_for("agent", r"event=decision action=resume reason='mission verified'",
                   timeout_s=60)
        marks["resumed"] = time.monotonic() - t0
    print({k: round(v, 1) for k, v in marks.items()})
