"""gcs/demo/processes.py: the demo's processes stop with it, however it is stopped, and sign with a
key made for the run."""

from __future__ import annotations

import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from gcs.demo.processes import Stopped, processes, run_key
from tests.services import ROOT, cmdline, descendants, running, service_env

linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="/proc and PR_SET_PDEATHSIG are Linux's")
FLYING = "both vehicles flying"
# What the demo runs once both flights are under way (the flight without replanning may
# already have ended on a slow machine, so it is not required).
EXPECTED = ("mavlink-sim", "onboard", "gcs serve", "multiprocessing")


def test_a_run_key_is_private_fresh_and_gone_afterwards() -> None:
    with run_key() as first, run_key() as second:
        assert stat.S_IMODE(first.stat().st_mode) == 0o600
        assert stat.S_IMODE(first.parent.stat().st_mode) == 0o700
        text = first.read_text()
        assert len(text.strip()) == 64 and int(text, 16) >= 0
        assert text != second.read_text()
    assert not first.exists() and not first.parent.exists()


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_stop_signal_stops_the_group_and_says_which(signum: int, tmp_path: Path) -> None:
    before = signal.getsignal(signum)
    with pytest.raises(Stopped) as info, processes(tmp_path) as group:
        child = group.start("sleeper", [sys.executable, "-c", "import time; time.sleep(60)"])
        os.kill(os.getpid(), signum)
        time.sleep(5)  # the handler raises before this ends
    assert info.value.signum == signum
    assert child.popen.returncode is not None
    assert signal.getsignal(signum) is before


@contextmanager
def _demo(out: Path) -> Iterator[tuple[subprocess.Popen[bytes], dict[int, int]]]:
    """``gcs demo`` at 10x (flights long enough to outlast start-up), and its process tree
    once both vehicles fly. Whatever survives the test is killed afterwards."""
    stdout = out / "demo.stdout"
    with open(stdout, "wb") as fh:
        demo = subprocess.Popen([sys.executable, "-m", "gcs", "demo", "--speedup", "10", "--out",
                                 str(out)], cwd=ROOT, env=service_env(), stdout=fh,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)
    tree: dict[int, int] = {}
    key_dirs: set[Path] = set()
    try:
        deadline = time.monotonic() + 240
        while FLYING not in stdout.read_text(errors="replace"):
            assert demo.poll() is None, stdout.read_text(errors="replace")
            assert time.monotonic() < deadline, stdout.read_text(errors="replace")
            time.sleep(0.2)
        tree = descendants(demo.pid)
        argvs = [cmdline(pid) for pid in tree]
        key_dirs = {Path(a).parent for argv in argvs for a in argv if a.endswith("signing.key")}
        commands = [" ".join(argv) for argv in argvs]
        assert all(any(e in c for c in commands) for e in EXPECTED), commands
        yield demo, tree
    finally:
        for pid, start in tree.items():
            if running(pid, start):
                os.kill(pid, signal.SIGKILL)
        if demo.poll() is None:
            demo.kill()
        demo.wait(10)
        for directory in key_dirs:  # a SIGKILLed demo cannot delete its key; the test does
            shutil.rmtree(directory, ignore_errors=True)


def _survivors(tree: dict[int, int], within_s: float) -> list[str]:
    deadline = time.monotonic() + within_s
    left = list(tree)
    while left and time.monotonic() < deadline:
        time.sleep(0.2)
        left = [pid for pid, start in tree.items() if running(pid, start)]
    return [" ".join(cmdline(pid)) for pid in left]


@linux_only
@pytest.mark.integration
@pytest.mark.slow
@pytest.mark.timeout(360)
def test_sighup_stops_every_process_of_the_demo(tmp_path: Path) -> None:
    """A closed terminal (SIGHUP): the demo stops its processes and their planner workers."""
    with _demo(tmp_path) as (demo, tree):
        demo.send_signal(signal.SIGHUP)
        assert demo.wait(30) == 128 + signal.SIGHUP
        assert _survivors(tree, within_s=10.0) == []


@linux_only
@pytest.mark.integration
@pytest.mark.slow
@pytest.mark.timeout(360)
def test_a_sigkilled_demo_takes_every_process_with_it(tmp_path: Path) -> None:
    """The demo cannot clean up after SIGKILL: its children see it die and stop themselves."""
    with _demo(tmp_path) as (demo, tree):
        demo.kill()
        demo.wait(10)
        assert _survivors(tree, within_s=15.0) == []


@linux_only
@pytest.mark.integration
@pytest.mark.slow
@pytest.mark.timeout(360)
def test_every_process_of_the_demo_signs_with_the_runs_key(tmp_path: Path) -> None:
    """One key file, mode 0600, on every service's command line; no link ran unsigned."""
    with _demo(tmp_path) as (demo, tree):
        keys = {}
        for pid in tree:
            argv = cmdline(pid)
            if any(name in " ".join(argv) for name in ("mavlink-sim", "onboard", "gcs")):
                assert "--signing-key-file" in argv, argv
                keys[pid] = argv[argv.index("--signing-key-file") + 1]
        (key,) = set(keys.values())
        assert stat.S_IMODE(Path(key).stat().st_mode) == 0o600
        demo.send_signal(signal.SIGTERM)
        demo.wait(30)
        assert not Path(key).exists()  # checked before the test's own clean-up
    logs = sorted((tmp_path / "logs").glob("*.log"))
    assert {p.stem for p in logs} >= {"sim_without", "sim_with", "onboard_agent", "gcs_upload",
                                      "gcs_serve", "gcs_start"}
    for log in logs:
        text = log.read_text(errors="replace")
        assert "running unsigned" not in text and f"key from file {key}" in text, log.name
