"""Running a service the way an operator does (a subprocess, its own session) and holding a UDP
port the way another process would, for the tests of what every service does at start-up."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIGNING_VARS = ("UAV_REPLAN_SIGNING_KEY", "UAV_REPLAN_SIGNING_KEY_FILE")


@contextmanager
def held_udp_port(*, reuse_address: bool = False) -> Iterator[int]:
    """A UDP port on 127.0.0.1 bound by a socket of ours. ``reuse_address`` binds it as
    pymavlink's udpin (and MAVProxy) do, the case where a second binder used to succeed."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        if reuse_address:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(("127.0.0.1", 0))
        yield int(sock.getsockname()[1])


def service_env(**extra: str) -> dict[str, str]:
    """The caller's environment without signing variables (a test names its key itself)."""
    env = {k: v for k, v in os.environ.items() if k not in SIGNING_VARS}
    return {**env, "MAVLINK20": "1", "MPLBACKEND": "Agg", "PYTHONPATH": str(ROOT),
            "PYTHONUNBUFFERED": "1", **extra}


def run_service(module: str, argv: list[str], *, timeout_s: float = 90.0,
                **extra_env: str) -> subprocess.CompletedProcess[str]:
    """``python -m module argv`` to its end; stdout and stderr captured as text."""
    return subprocess.run([sys.executable, "-m", module, *argv], cwd=ROOT,
                          env=service_env(**extra_env), capture_output=True, text=True,
                          timeout=timeout_s, stdin=subprocess.DEVNULL, start_new_session=True)


def refused_port(res: subprocess.CompletedProcess[str], port: int, prog: str) -> bool:
    """Exit 2 with ``prog: error: ...`` naming the port on stderr, and no traceback."""
    return (res.returncode == 2 and f"{prog}: error:" in res.stderr
            and f"port {port}" in res.stderr and "Traceback" not in res.stderr)


def key_file(directory: Path, *, mode: int) -> Path:
    """A passphrase key file with the given permissions."""
    path = directory / "signing.key"
    path.write_text("uav-replan service test key\n", encoding="utf-8")
    path.chmod(mode)
    return path


def warned_unsigned(text: str) -> bool:
    """A WARNING line saying a link runs unsigned (the services' stderr formats carry the level)."""
    return any("WARNING" in line and "running unsigned" in line for line in text.splitlines())


# --- process trees, read from /proc (Linux) ---------------------------------------------------
def _stat(pid: int) -> tuple[str, int, int] | None:
    """(state, ppid, start time) of a process, None if it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    fields = text[text.rindex(")") + 2:].split()  # the name in parentheses may hold spaces
    return fields[0], int(fields[1]), int(fields[19])


def descendants(root: int) -> dict[int, int]:
    """Every live descendant of ``root``: pid -> start time (which tells a reused pid apart)."""
    children: dict[int, list[int]] = {}
    starts: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and (st := _stat(int(entry.name))) is not None and st[0] != "Z":
            children.setdefault(st[1], []).append(int(entry.name))
            starts[int(entry.name)] = st[2]
    found: dict[int, int] = {}
    todo = list(children.get(root, []))
    while todo:
        pid = todo.pop()
        found[pid] = starts[pid]
        todo += children.get(pid, [])
    return found


def running(pid: int, start: int) -> bool:
    """That process (not a later one with its pid) still exists and is no zombie."""
    st = _stat(pid)
    return st is not None and st[2] == start and st[0] != "Z"


def still_running(procs: dict[int, int], *, within_s: float = 10.0) -> list[int]:
    """The processes of ``procs`` (pid -> start time) still running after up to ``within_s``."""
    deadline = time.monotonic() + within_s
    while any(running(p, s) for p, s in procs.items()) and time.monotonic() < deadline:
        time.sleep(0.1)
    return [p for p, s in procs.items() if running(p, s)]


def kill_left(procs: dict[int, int]) -> None:
    """SIGKILL to whatever of ``procs`` a failed test left running."""
    for pid, start in procs.items():
        if running(pid, start):
            os.kill(pid, signal.SIGKILL)


def cmdline(pid: int) -> list[str]:
    try:
        raw = Path(f"/proc/{pid}/cmdline").read_bytes()
    except (FileNotFoundError, ProcessLookupError):
        return []
    return [part.decode(errors="replace") for part in raw.split(b"\0") if part]
