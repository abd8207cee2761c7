"""A docs/sitl.md walkthrough as a test runs it: each step's command localised (docs_commands),
run or started in its own process group with its log in the test's folder, and every process
stopped at the end."""

from __future__ import annotations

import contextlib
import os
import re
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

from gcs.sitl.autopilot import stop_group
from tests.sitl import docs_commands

BIN = Path(sys.executable).parent


class Walk:
    def __init__(self, workdir: Path, *, folder_in_docs: str, px4_build: Path | None = None,
                 ardupilot: Path | None = None) -> None:
        self.workdir = workdir
        self.scratch = workdir / Path(folder_in_docs).name  # the docs' /tmp/... folder
        self._where = {"px4_build": px4_build, "ardupilot": ardupilot,
                       "workdir": self.scratch, "folder_in_docs": folder_in_docs}
        # The project's programs first on the PATH, as in the user's activated venv.
        self.env = {**os.environ, "MAVLINK20": "1", "PYTHONUNBUFFERED": "1",
                    "XDG_STATE_HOME": str(workdir / "state"),
                    "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
        self.procs: list[subprocess.Popen[bytes]] = []
        self.logs: dict[str, Path] = {}

    def text(self, step: str) -> str:
        return docs_commands.localise(step, **self._where)  # type: ignore[arg-type]

    def argv(self, step: str) -> list[str]:
        argv = docs_commands.argv(step, **self._where)  # type: ignore[arg-type]
        assignments = [a for a in argv if re.fullmatch(r"[A-Z_][A-Z0-9_]*=\S*", a)]
        argv = argv[len(assignments):]
        if argv[0] in ("gcs", "onboard", "python"):
            argv[0] = sys.executable if argv[0] == "python" else str(BIN / argv[0])
        return ["env", *assignments, *argv] if assignments else argv

    def start(self, name: str, argv: list[str]) -> subprocess.Popen[bytes]:
        log = self.workdir / f"{name}.log"
        self.logs[name] = log
        with log.open("ab") as out:
            proc = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT,
                                    stdin=subprocess.DEVNULL, env=self.env,
                                    start_new_session=True)
        self.procs.append(proc)
        return proc

    def run(self, name: str, argv: list[str], *, timeout_s: float) -> tuple[int, str]:
        proc = self.start(name, argv)
        proc.wait(timeout=timeout_s)
        return proc.returncode, self.logs[name].read_text(errors="replace")

    def bash(self, name: str, step: str, *, timeout_s: float,
             codes: tuple[int, ...] = (0,)) -> str:
        code, out = self.run(name, ["bash", "-c", self.text(step)], timeout_s=timeout_s)
        assert code in codes, out[-2000:]
        return out

    def until_exit_0(self, name: str, step: str, *, within_s: float) -> str:
        """Run the step again while it exits 4 (the docs' "run it again"), until it exits 0."""
        deadline = time.monotonic() + within_s
        while True:
            code, out = self.run(name, self.argv(step), timeout_s=150)
            if code == 0:
                return out
            assert code == 4 and time.monotonic() < deadline, out[-2000:]
            time.sleep(3)

    def wait_for(self, name: str, pattern: str, *, timeout_s: float) -> str:
        rx, deadline = re.compile(pattern), time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for line in self.logs[name].read_text(errors="replace").splitlines():
                if rx.search(line):
                    return line
            time.sleep(0.2)
        raise AssertionError(f"{name} logged no {pattern!r} within {timeout_s:g} s:\n"
                             + self.logs[name].read_text(errors="replace")[-3000:])

    def stop(self, proc: subprocess.Popen[bytes]) -> None:
        stop_group(proc, grace_s=15.0)


@contextlib.contextmanager
def walking(walk: Walk) -> Iterator[Walk]:
    """``walk``, every process it started stopped at the end."""
    try:
        yield walk
    finally:
        for proc in reversed(walk.procs):
            if proc.poll() is None:
                walk.stop(proc)


def kinds(steps: list[str], names: list[tuple[str, str]]) -> list[str]:
    """Each step's name: the one of ``names`` (name, pattern) whose pattern it matches."""
    found = []
    for step in steps:
        hits = [name for name, rx in names if re.search(rx, step, re.MULTILINE | re.DOTALL)]
        assert len(hits) == 1, f"docs/sitl.md step matches {hits}, not one of the steps:\n{step}"
        found.append(hits[0])
    return found
