"""gcs/procs.py: children that die with their parent, even one that is SIGKILLed (Linux)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from tests.services import ROOT, descendants, running, service_env

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="PR_SET_PDEATHSIG is Linux's")

POPEN_PARENT = """
import subprocess, sys, time
from gcs.procs import popen_kwargs
subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"], **popen_kwargs())
print("started", flush=True)
time.sleep(120)
"""

POOL_PARENT = """
import multiprocessing, os, time
from concurrent.futures import ProcessPoolExecutor
from gcs.procs import pool_kwargs
if __name__ == "__main__":
    pool = ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn"),
                               **pool_kwargs())
    [f.result() for f in [pool.submit(os.getpid) for _ in range(2)]]
    print("started", flush=True)
    time.sleep(120)
"""


def _parent(code: str) -> tuple[subprocess.Popen[str], dict[int, int]]:
    """A parent running ``code``, and its descendants once it says they started."""
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, env=service_env(),
                            stdout=subprocess.PIPE, text=True, start_new_session=True)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "started"
    return proc, descendants(proc.pid)


def _survivors(procs: dict[int, int], within_s: float) -> list[int]:
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        left = [pid for pid, start in procs.items() if running(pid, start)]
        if not left:
            return []
        time.sleep(0.1)
    return left


def _cleanup(procs: dict[int, int]) -> None:
    for pid, start in procs.items():
        if running(pid, start):
            os.kill(pid, signal.SIGKILL)


def test_a_popen_child_dies_when_its_parent_is_sigkilled() -> None:
    parent, children = _parent(POPEN_PARENT)
    try:
        assert len(children) == 1
        parent.kill()
        parent.wait(10)
        assert _survivors(children, within_s=5.0) == []
    finally:
        _cleanup(children)


def test_pool_workers_die_when_their_parent_is_sigkilled() -> None:
    """Spawned ProcessPoolExecutor workers (gcs serve's planners) hold the pool's pipes open
    themselves, so without the initializer they would wait for work forever."""
    parent, workers = _parent(POOL_PARENT)
    try:
        assert len(workers) >= 2  # the workers (and multiprocessing's resource tracker)
        parent.kill()
        parent.wait(10)
        assert _survivors(workers, within_s=5.0) == []
    finally:
        _cleanup(workers)


def test_a_child_whose_parent_died_before_it_asked_ends_itself() -> None:
    """The parent pid it was given is not its parent (any more): SIGTERM to itself at once."""
    res = subprocess.run([sys.executable, "-c", "from gcs.procs import die_with_parent; "
                          "die_with_parent(1 << 22); print('survived')"], cwd=ROOT,
                         env=service_env(), capture_output=True, text=True, timeout=60)
    assert res.returncode == -signal.SIGTERM and "survived" not in res.stdout
