"""The demo's process orchestration: simulator, onboard agent and GCS daemon as separate processes
on loopback, and a flight without replanning beside it. Every process is started in its own
session and torn down (SIGTERM, then SIGKILL) however the demo ends: SIGINT (Ctrl-C), SIGTERM and
SIGHUP stop them in order, and a demo that is SIGKILLed takes them with it (``gcs/procs.py``).
Every link is signed with a key made for the run (``run_key``), which no other run shares.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import FrameType

from gcs.procs import popen_kwargs

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class DemoError(RuntimeError):
    """A demo step failed; the message says which and where its log is."""


class Stopped(KeyboardInterrupt):
    """A stop signal arrived (SIGINT, SIGTERM or SIGHUP); ``signum`` says which."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def free_udp_ports(n: int) -> list[int]:
    """n distinct UDP ports free on 127.0.0.1 right now."""
    socks, ports = [], []
    for _ in range(n):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        socks.append(s)
        ports.append(s.getsockname()[1])
    for s in socks:
        s.close()
    return ports


def bin_path(name: str) -> str:
    """The console script beside this interpreter (the venv's), falling back to PATH."""
    candidate = Path(sys.executable).with_name(name)
    return str(candidate) if candidate.exists() else name


@dataclass
class Proc:
    name: str
    popen: subprocess.Popen[bytes]
    log_path: Path

    def alive(self) -> bool:
        return self.popen.poll() is None

    def text(self) -> str:
        return self.log_path.read_text(errors="replace") if self.log_path.exists() else ""

    def wait_line(self, pattern: str, timeout_s: float, *, after: int = 0) -> str:
        """Block until the log (from character ``after`` on) has a line matching ``pattern``;
        DemoError if the process exits first or ``timeout_s`` passes."""
        rx = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for line in self.text()[after:].splitlines():
                if rx.search(line):
                    return line
            if not self.alive():
                raise DemoError(f"{self.name} exited (code {self.popen.returncode}) before "
                                f"{pattern!r}; see {self.log_path}")
            time.sleep(0.05)
        raise DemoError(f"{self.name} did not log {pattern!r} within {timeout_s:g} s; see "
                        f"{self.log_path}")


class ProcessGroup:
    """Started processes, stopped in reverse order on exit."""

    def __init__(self, log_dir: Path) -> None:
        self.log_dir = log_dir
        self.procs: list[Proc] = []

    def start(self, name: str, argv: list[str]) -> Proc:
        log_path = self.log_dir / f"{name}.log"
        env = {**os.environ, "MAVLINK20": "1", "PYTHONUNBUFFERED": "1", "MPLBACKEND": "Agg"}
        with open(log_path, "wb") as fh:  # the child keeps its own copy of the descriptor
            popen = subprocess.Popen(argv, stdout=fh, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, env=env, **popen_kwargs())
        proc = Proc(name=name, popen=popen, log_path=log_path)
        self.procs.append(proc)
        return proc

    def run(self, name: str, argv: list[str], *, timeout_s: float) -> str:
        """Start a command, wait for it and return its log; DemoError on failure. It is one of
        the group's processes meanwhile, so a stop signal stops it too."""
        proc = self.start(name, argv)
        try:
            proc.popen.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired as exc:
            raise DemoError(f"{name} still running after {timeout_s:.0f} s; see "
                            f"{proc.log_path}") from exc
        if proc.popen.returncode != 0:
            raise DemoError(f"{name} failed with exit code {proc.popen.returncode}; see "
                            f"{proc.log_path}")
        return proc.log_path.read_text(errors="replace")

    def stop_all(self, grace_s: float = 5.0) -> None:
        for proc in reversed(self.procs):
            if proc.alive():
                try:
                    os.killpg(proc.popen.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass
        deadline = time.monotonic() + grace_s
        for proc in self.procs:
            left = max(deadline - time.monotonic(), 0.1)
            try:
                proc.popen.wait(timeout=left)
            except subprocess.TimeoutExpired:
                try:
                    os.killpg(proc.popen.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                proc.popen.wait(timeout=5)


def _raise_stopped(signum: int, frame: FrameType | None) -> None:
    raise Stopped(signum)


def _ignore(signum: int, frame: FrameType | None) -> None:
    """A second stop signal while stopping: the stop already under way finishes."""


@contextmanager
def processes(log_dir: Path) -> Iterator[ProcessGroup]:
    """A group whose processes are stopped when the block ends, a stop signal included (it
    raises ``Stopped`` in the block). SIGHUP counts: a closed terminal must not orphan them."""
    group = ProcessGroup(log_dir)
    previous = {sig: signal.getsignal(sig) for sig in STOP_SIGNALS}
    for sig in STOP_SIGNALS:
        signal.signal(sig, _raise_stopped)
    try:
        yield group
    finally:
        for sig in STOP_SIGNALS:
            signal.signal(sig, _ignore)
        try:
            group.stop_all()
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)


@contextmanager
def run_key() -> Iterator[Path]:
    """A fresh signing key (64 hex digits) for one run, mode 0600 in a private temporary
    directory, deleted when the run ends. Nothing outside the run can sign with it."""
    with tempfile.TemporaryDirectory(prefix="uav-replan-demo-") as directory:
        path = Path(directory) / "signing.key"
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w", encoding="ascii") as fh:
            fh.write(secrets.token_hex(32) + "\n")
        yield path


def wait_for_line(proc: Proc, pattern: str, timeout_s: float) -> str:
    """Block until the process's log has a line matching ``pattern`` (``Proc.wait_line``)."""
    return proc.wait_line(pattern, timeout_s)


@dataclass(frozen=True, slots=True, kw_only=True)
class RunFiles:
    truth_log: Path
    outcome: Path
    gcs_log: Path | None


def signed(key: Path) -> list[str]:
    """The flag every process of the run gets: they all sign and check with the run's key."""
    return ["--signing-key-file", str(key)]


def sim_argv(scenario: str, *, links: list[str], speedup: float, truth: Path, outcome: Path,
             autostart: bool, seed: int, key: Path) -> list[str]:
    argv = [bin_path("mavlink-sim"), "run", "--scenario", scenario, "--speedup", str(speedup),
            "--log", str(truth), "--outcome", str(outcome), "--exit-on-end", "--seed", str(seed),
            *signed(key)]
    for url in links:
        argv += ["--link", url]
    if autostart:
        argv.append("--autostart")
    return argv


def without_replanning(group: ProcessGroup, *, scenario: str, out: Path, speedup: float,
                       seed: int, key: Path) -> tuple[Proc, RunFiles]:
    """The vehicle alone flies its original mission; nobody watches its health."""
    (port,) = free_udp_ports(1)
    files = RunFiles(truth_log=out / "truth_without.jsonl", outcome=out / "outcome_without.json",
                     gcs_log=None)
    sim = group.start("sim_without", sim_argv(
        scenario, links=[f"udpout:127.0.0.1:{port}"], speedup=speedup, truth=files.truth_log,
        outcome=files.outcome, autostart=True, seed=seed, key=key))
    return sim, files


def with_replanning(group: ProcessGroup, *, scenario: str, out: Path, speedup: float,
                    seed: int, log_dir: Path, key: Path) -> tuple[Proc, RunFiles]:
    """Simulator, agent and daemon as processes; the GCS uploads, the operator starts."""
    gcs_port, agent_port, operator_port = free_udp_ports(3)
    files = RunFiles(truth_log=out / "truth_with.jsonl", outcome=out / "outcome_with.json",
                     gcs_log=log_dir / "gcs_serve.log")
    sim = group.start("sim_with", sim_argv(
        scenario, links=[f"udpout:127.0.0.1:{gcs_port}", f"udpout:127.0.0.1:{agent_port}",
                         f"udpout:127.0.0.1:{operator_port}"],
        speedup=speedup, truth=files.truth_log, outcome=files.outcome, autostart=False, seed=seed,
        key=key))
    wait_for_line(sim, r"ready", 20.0)
    agent = group.start("onboard_agent", [bin_path("onboard"), "run", "--connect",
                                          f"udpin:127.0.0.1:{agent_port}", "--scenario", scenario,
                                          *signed(key)])
    wait_for_line(agent, r"event=agent_ready", 20.0)
    state_dir = out / "gcs"
    group.run("gcs_upload", [bin_path("gcs"), "upload", "--scenario", scenario, "--connect",
                             f"udpin:127.0.0.1:{gcs_port}", "--json", "--state-dir",
                             str(state_dir), *signed(key)], timeout_s=60.0)
    serve = group.start("gcs_serve", [bin_path("gcs"), "serve", "--connect",
                                      f"udpin:127.0.0.1:{gcs_port}", "--plain",
                                      "--scenario", scenario, "--state-dir", str(state_dir),
                                      *signed(key)])
    # The daemon must know the vehicle (its heartbeat) before any request can arrive.
    wait_for_line(serve, r"event=vehicle_seen", 30.0)
    group.run("gcs_start", [bin_path("gcs"), "start", "--connect",
                            f"udpin:127.0.0.1:{operator_port}", "--json", *signed(key)],
              timeout_s=30.0)
    return sim, files


def wait_exit(proc: Proc, timeout_s: float) -> None:
    try:
        proc.popen.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired as exc:
        raise DemoError(f"{proc.name} still running after {timeout_s:.0f} s; see "
                        f"{proc.log_path}") from exc


def read_outcome(path: Path) -> dict[str, object]:
    if not path.exists():
        raise DemoError(f"no outcome written at {path}")
    return json.loads(path.read_text())


def replan_latencies(gcs_log: Path | None) -> list[float]:
    """GCS latency of each uploaded replan: request received -> UPLOADED sent (readback incl.)."""
    if gcs_log is None or not gcs_log.exists():
        return []
    out = []
    for line in gcs_log.read_text(errors="replace").splitlines():
        if "event=replan_status" in line and "state=uploaded" in line:
            m = re.search(r"latency_s=([0-9.]+)", line)
            if m:
                out.append(float(m.group(1)))
    return out
