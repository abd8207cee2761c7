"""The SITL launchers start the autopilot in its own session and tied to their own life: a
launcher that is SIGKILLed takes the autopilot with it. A script stands in for the binary."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from tests.services import ROOT, descendants, running, service_env

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="PR_SET_PDEATHSIG is Linux's")


def _fake_autopilot(path: Path, ready_text: str) -> Path:
    """An executable that prints what the launcher waits for, then runs until stopped."""
    path.write_text(f"#!{sys.executable}\n" + textwrap.dedent(f"""\
        import time
        print({ready_text!r}, flush=True)
        time.sleep(120)
        """))
    path.chmod(0o755)
    return path


ARDUPILOT_LAUNCHER = """
import sys, time
from pathlib import Path
from gcs.sitl.autopilot import ardupilot
from missions.loader import load_scenario
work = Path(sys.argv[1])
(work / "defaults.parm").write_text("")
with ardupilot(Path(sys.argv[2]), work / "run", load_scenario("default"), speedup=1.0,
               defaults=work / "defaults.parm", ready_timeout_s=30.0):
    print("started", flush=True)
    time.sleep(120)
"""

PX4_LAUNCHER = """
import sys, time
from pathlib import Path
import gcs.sitl.px4 as px4
work = Path(sys.argv[1])
px4.LOCK_FILE = work / "px4-sock-0"  # not the machine's own: another PX4 may be running
binary = Path(sys.argv[2])
with px4._running(binary, binary.parents[1] / "etc", work, {}, work / "px4.log", 30.0):
    print("started", flush=True)
    time.sleep(120)
"""


def _launched(code: str, work: Path, binary: Path) -> tuple[subprocess.Popen[str], dict[int, int]]:
    proc = subprocess.Popen([sys.executable, "-c", code, str(work), str(binary)], cwd=ROOT,
                            env=service_env(), stdout=subprocess.PIPE, text=True,
                            start_new_session=True)
    assert proc.stdout is not None
    line = proc.stdout.readline().strip()
    if line != "started":
        proc.kill()
        raise AssertionError(f"the launcher did not start the fake autopilot: {line!r}")
    return proc, descendants(proc.pid)


def _assert_dies_with_its_launcher(proc: subprocess.Popen[str], children: dict[int, int]
                                   ) -> None:
    try:
        assert len(children) == 1
        [pid] = children
        assert os.getsid(pid) == pid, "the autopilot is not in a session of its own"
        proc.kill()
        proc.wait(10)
        deadline = time.monotonic() + 5.0
        while running(pid, children[pid]) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not running(pid, children[pid]), "the autopilot outlived its killed launcher"
    finally:
        for pid, start in children.items():
            if running(pid, start):
                os.kill(pid, signal.SIGKILL)


def test_the_ardupilot_launcher_takes_its_autopilot_with_it_when_killed(tmp_path: Path) -> None:
    from gcs.sitl.autopilot import port_taken

    if port_taken(5760):
        pytest.skip("TCP 5760 is held by another SITL on this machine: the launcher refuses")
    binary = _fake_autopilot(tmp_path / "arducopter", "Waiting for connection")
    _assert_dies_with_its_launcher(*_launched(ARDUPILOT_LAUNCHER, tmp_path, binary))


def test_the_px4_launcher_takes_its_autopilot_with_it_when_killed(tmp_path: Path) -> None:
    (tmp_path / "build" / "bin").mkdir(parents=True)
    (tmp_path / "build" / "etc").mkdir()
    binary = _fake_autopilot(tmp_path / "build" / "bin" / "px4", "Startup script returned")
    _assert_dies_with_its_launcher(*_launched(PX4_LAUNCHER, tmp_path, binary))
