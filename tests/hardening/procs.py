"""The parts as real processes (``mavlink-sim``, ``onboard``, ``gcs``), logs in files, torn down
by pid (SIGTERM, then SIGKILL) whatever the test does."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from gcs.demo.processes import DemoError
from gcs.demo.processes import Proc as DemoProc

ROOT = Path(__file__).resolve().parents[2]


class Proc(DemoProc):
    """The demo's process record, with what the tests read from and do to it."""

    def wait_line(self, pattern: str, timeout_s: float, *, after: int = 0) -> str:
        """The first log line (from character ``after`` on) that matches ``pattern``; a failed
        wait shows the log's tail."""
        try:
            return super().wait_line(pattern, timeout_s, after=after)
        except DemoError as exc:
            raise AssertionError(f"{exc}:\n{self.text()[-3000:]}") from None

    def kill(self) -> None:
        """SIGKILL to the process and its children (the daemon's planner workers): a crash."""
        if self.alive():
            os.killpg(self.popen.pid, signal.SIGKILL)
            self.popen.wait(5)

    def stop(self, grace_s: float = 5.0) -> None:
        if self.alive():
            self.popen.send_signal(signal.SIGTERM)
            try:
                self.popen.wait(grace_s)
            except subprocess.TimeoutExpired:
                os.killpg(self.popen.pid, signal.SIGKILL)
                self.popen.wait(5)


class Procs:
    def __init__(self, log_dir: Path) -> None:
        self.log_dir = log_dir
        self.procs: list[Proc] = []

    def start(self, name: str, argv: list[str], *, env: dict[str, str] | None = None) -> Proc:
        log_path = self.log_dir / f"{name}.{len(self.procs)}.log"
        full_env = {**os.environ, "MAVLINK20": "1", "PYTHONUNBUFFERED": "1",
                    "PYTHONPATH": str(ROOT), **(env or {})}
        for var in ("UAV_REPLAN_SIGNING_KEY", "UAV_REPLAN_SIGNING_KEY_FILE"):
            if env is None or var not in env:
                full_env.pop(var, None)
        with open(log_path, "wb") as fh:
            popen = subprocess.Popen([sys.executable, "-m", *argv], cwd=ROOT, env=full_env,
                                     stdout=fh, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True)
        proc = Proc(name=name, popen=popen, log_path=log_path)
        self.procs.append(proc)
        return proc

    def run(self, name: str, argv: list[str], *, env: dict[str, str] | None = None,
            timeout_s: float = 60.0) -> Proc:
        """Start and wait for exit; AssertionError with the log on a non-zero code."""
        proc = self.start(name, argv, env=env)
        proc.popen.wait(timeout_s)
        assert proc.popen.returncode == 0, f"{name} exited {proc.popen.returncode}:\n{proc.text()}"
        return proc

    def stop_all(self) -> None:
        for proc in reversed(self.procs):
            proc.stop()


@contextmanager
def processes(log_dir: Path) -> Iterator[Procs]:
    group = Procs(log_dir)
    try:
        yield group
    finally:
        group.stop_all()
