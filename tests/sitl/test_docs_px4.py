"""docs/sitl.md's PX4 walkthrough, run as written (paths and 0.0.0.0 localised, see
docs_commands): the vehicle, its parameters and second boot, the upload, the agent, the start,
the daemon, the fault by hand and what the docs say to expect after it, then the GCS on a
MAVLink instance of its own ("Beside QGroundControl").

Each step of the section (a ```sh block or an inline command) is one of STEPS, in that order;
the first test checks that on every run, so a command added to the docs without being run here
fails it.
"""

from __future__ import annotations

import contextlib
import re
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from gcs.sitl.px4 import fault_params, vehicle_params
from tests.sitl import docs_commands
from tests.sitl.px4_flight import px4_binary, scenario_for_px4
from tests.sitl.walk import Walk, kinds, walking

SECTION = "PX4 (SIH, headless)"
LOCK_FILE = Path("/tmp/px4-sock-0")
# (name, what identifies the step), in the docs' order.
STEPS = [
    ("boot", r"^mkdir -p /tmp/px4 && cd /tmp/px4\n.*bin/px4 -d -w /tmp/px4 "),
    ("vehicle", r"px4-param set \$p; done\n.*px4-shutdown"),
    ("upload", r"^gcs upload .*udpin:0\.0\.0\.0:14550"),
    ("agent", r"^UAV_AGENT_BATTERY__VOLTAGE_NOISE_V=0\.05 \\\n"
              r"onboard run --connect udpin:0\.0\.0\.0:14540 --gcs "),
    ("start", r"^gcs start --connect udpin:0\.0\.0\.0:14550"),
    ("serve", r"^gcs serve .*14550 .*14551$"),
    ("fault", r"px4-param set BAT1_N_CELLS 3"),
    ("instance", r"px4-mavlink start -u \d+ -o 14560 "),
    ("own_port", r"^gcs upload .*14560 .*\ngcs serve .*14560 .*14551\n$"),
]
PARAM = re.compile(r'"?([A-Z0-9_]+) ([0-9.]+)"?')


def _kinds(steps: list[str]) -> list[str]:
    return kinds(steps, STEPS)


def test_the_walkthrough_below_runs_every_px4_step_of_the_docs() -> None:
    steps = docs_commands.steps(docs_commands.section(SECTION))
    assert _kinds(steps) == [name for name, _ in STEPS]


def _params(block: str) -> dict[str, float]:
    return {name: float(value) for line in block.splitlines() if "px4-param" in line
            or line.strip().startswith(("for p", '"'))
            for name, value in PARAM.findall(line)}


def test_the_docs_set_the_parameters_the_demo_sets(tmp_path: Path) -> None:
    """The vehicle's and the fault's parameters by hand are gcs.sitl.px4's."""
    steps = dict(zip(_kinds(docs_commands.steps(docs_commands.section(SECTION))),
                     docs_commands.steps(docs_commands.section(SECTION)), strict=True))
    scenario = scenario_for_px4(tmp_path)
    assert _params(steps["vehicle"]) == {p.name: float(p.value)
                                         for p in vehicle_params(scenario)}
    assert _params(steps["fault"]) == {p.name: float(p.value) for p in fault_params(scenario)}


def _boot(w: Walk, step: str) -> subprocess.Popen[bytes]:
    with contextlib.suppress(FileNotFoundError):
        LOCK_FILE.unlink()
    name = f"px4-{sum(n.startswith('px4-') for n in w.logs) + 1}"
    proc = w.start(name, ["bash", "-c", w.text(step)])
    deadline = time.monotonic() + 120
    while "Startup script returned" not in w.logs[name].read_text(errors="replace"):
        assert time.monotonic() < deadline, w.logs[name].read_text()[-2000:]
        time.sleep(0.5)
    return proc


@contextlib.contextmanager
def _walk(workdir: Path) -> Iterator[Walk]:
    try:
        with walking(Walk(workdir, folder_in_docs="/tmp/px4",
                          px4_build=px4_binary().parents[1])) as walk:
            yield walk
    finally:
        with contextlib.suppress(FileNotFoundError):
            LOCK_FILE.unlink()


@pytest.mark.sitl
@pytest.mark.integration
@pytest.mark.timeout(1200)
def test_the_px4_walkthrough_flies_replans_after_the_fault_by_hand(tmp_path: Path) -> None:
    px4_binary()
    steps = dict(zip(_kinds(docs_commands.steps(docs_commands.section(SECTION))),
                     docs_commands.steps(docs_commands.section(SECTION)), strict=True))
    t0 = time.monotonic()
    marks: dict[str, float] = {}
    with _walk(tmp_path) as w:
        first = _boot(w, steps["boot"])
        # px4-shutdown exits 255 as PX4 goes (the docs say so); PX4 must then be gone.
        w.bash("vehicle", steps["vehicle"], timeout_s=90, codes=(0, 255))
        first.wait(timeout=60)
        _boot(w, steps["boot"])  # "Then start PX4 again with step 1's command"
        marks["booted_twice"] = time.monotonic() - t0

        code, out = w.run("upload", w.argv(steps["upload"]), timeout_s=150)
        assert code == 0, out[-2000:]
        crc = re.search(r"21 items uploaded and verified \(crc32 ([0-9a-f]{8}), px4\)", out)
        assert crc, out[-2000:]

        w.start("agent", w.argv(steps["agent"]) + ["--plain"])
        w.wait_for("agent", rf"event=mission items=21 crc32={crc.group(1)}", timeout_s=90)

        # "Until PX4's estimator has a position it refuses to arm ...: run it again"
        w.until_exit_0("start", steps["start"], within_s=150)
        marks["started"] = time.monotonic() - t0

        serve = w.start("serve", w.argv(steps["serve"]) + ["--plain"])
        w.wait_for("serve", r"event=serving", timeout_s=120)
        w.wait_for("agent", r"event=current_from_model", timeout_s=60)  # armed and flying
        time.sleep(30)

        w.bash("fault", steps["fault"], timeout_s=60)
        marks["fault"] = time.monotonic() - t0
        w.wait_for("agent", r"event=fault type=cell_loss", timeout_s=60)
        w.wait_for("agent", r"event=decision action=hold_and_request_replan", timeout_s=30)
        w.wait_for("serve", r"event=replan_status .*state=uploaded", timeout_s=60)
        w.wait_for("agent", r"event=decision action=resume reason='mission verified'",
                   timeout_s=60)
        marks["resumed"] = time.monotonic() - t0

        # Beside QGroundControl: the GCS's own MAVLink instance and port.
        w.stop(serve)
        code, out = w.run("instance", w.argv(steps["instance"]), timeout_s=30)
        assert code == 0, out
        upload_line, serve_line = steps["own_port"].strip().splitlines()
        code, out = w.run("upload-14560", w.argv(upload_line), timeout_s=150)
        assert code == 0 and "uploaded and verified" in out, out[-2000:]
        w.start("serve-14560", w.argv(serve_line) + ["--plain"])
        w.wait_for("serve-14560", r"event=vehicle_seen sysid=1 compid=1 .*"
                   r"link=udpin:127\.0\.0\.1:14560", timeout_s=120)
        w.wait_for("serve-14560", r"event=peer_added link=udpin:127\.0\.0\.1:14551 .*"
                   r"sender=1/191", timeout_s=60)
    print({k: round(v, 1) for k, v in marks.items()})
