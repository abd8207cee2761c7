"""Floods at the GCS daemon's and the onboard agent's UDP ports while a vehicle replans; the rate
each sustains; how much a sender who never authenticated gets back from each service.

Run: .venv/bin/python bench/bench_flood.py [--flood-s 10] [--rates 2000,5000,10000,20000,40000]
     [--step-s 3] [--amplification-frames 3000] [--out out/] [--skip-ramp]

Every part is a real process on 127.0.0.1, all signed with one key, as
tests/hardening/test_daemon_crash.py starts them: ``mavlink-sim run`` (default scenario, 20x, a
series cell loss 207 s into the flight, plus a ``udpin`` link for the amplification rows),
``onboard run``, ``gcs upload``, ``gcs serve`` and ``gcs start``. One flight per flood row:

- ``burst``: 100 random 60 KB datagrams in about 0.4 s, sent as the agent decides to hold and
  request a plan;
- ``mixed``: ``--flood-s`` of mixed traffic at 5,000 frames/s starting 5 s after take-off, so the
  fault, the request, the planning and the upload fall inside it: a third each garbage
  (20..1500 random bytes), valid-CRC unsigned frames and frames signed with another key, the
  frames HEARTBEAT, PING, MISSION_REQUEST_LIST, COMMAND_LONG and REPLAN_REQUEST.

During each flood a prober, signed with the key, asks each service something every 0.5 s
(re-asking every 0.5 s until answered, as the parts' own requests do) and times the answer from
the first ask: the GCS a REPLAN_REQUEST from vehicle 2's agent (vehicle 2's autopilot
heartbeat comes from the prober too, it has no mission: REFUSED no_mission is the answer), the
agent half of a LEG_BUDGETS (its LEG_BUDGETS_ACK is the answer). A probe is answered in time
within the planner deadline + 1 s (2.5 s). The flight's own replan is read from the logs: the
agent's request to its first UPLOADED status, and whether the agent resumed the mission; any
``vehicle_lost`` of vehicle 1 in the daemon's log fails the row.

``ramp``: in one more flight, mixed floods at each rate of ``--rates`` for ``--step-s`` each,
per service; a rate is sustained when every probe of its step was answered in time.
``amplification``: per service (the daemon's and the agent's udpin ports, the simulator's
``udpin`` link), ``--amplification-frames`` frames that draw answers (PING,
MISSION_REQUEST_LIST, COMMAND_LONG REQUEST_MESSAGE) unsigned and signed with another key, plus
100 one-datagram senders; bytes received back per byte sent. A control row sends the same frames
signed with the key: those are answered. Prints tables, writes
out/bench_flood.json.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import multiprocessing  # noqa: E402
import platform  # noqa: E402
import random  # noqa: E402
import re  # noqa: E402
import socket  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Iterator  # noqa: E402
from contextlib import contextmanager  # noqa: E402
from dataclasses import asdict, dataclass, field  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from missions.mavlink import uav_replan_dialect as mavlink  # noqa: E402
from missions.mavlink.identity import (  # noqa: E402
    AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID,
)
from missions.mavlink.signing import SigningKey, secure_link  # noqa: E402
from mavlink_sim.endpoint.links import new_parser, parse_datagram  # noqa: E402
from tests.hardening.procs import Proc, Procs  # noqa: E402
from tests.hardening.signed import KEY, PASSPHRASE, WRONG_KEY, key_file  # noqa: E402
from tests.mavlink_sim.live import free_udp_port  # noqa: E402

DEADLINE_S = 1.5  # gcs serve's default planner deadline
ANSWER_LIMIT_S = DEADLINE_S + 1.0
PROBE_EVERY_S = 0.5
MIXED_RATE_HZ = 5000
BURST_DATAGRAMS, BURST_BYTES, BURST_S = 100, 60_000, 0.4
SPEEDUP = 20
PROBER_VEHICLE = 2  # the prober's own vehicle (autopilot heartbeat and agent requests)
LOG_TIME = re.compile(r"^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d),(\d{3}) ")


# --- frames ------------------------------------------------------------------------------------

def _mav(system: int, component: int, key: SigningKey | None, link_id: int) -> Any:
    mav = mavlink.MAVLink(None, srcSystem=system, srcComponent=component)
    if key is not None:
        secure_link(mav, key, policy="require_signed", link_id=link_id)
    return mav


def _packed(mav: Any, msg: Any) -> bytes:
    buf = bytes(msg.pack(mav))
    mav.seq = (mav.seq + 1) % 256
    return buf


def answer_drawing(mav: Any, target_system: int, target_component: int, k: int) -> Any:
    """PING, MISSION_REQUEST_LIST or COMMAND_LONG(REQUEST_MESSAGE HOME_POSITION), in turn."""
    kind = k % 3
    if kind == 0:
        return mav.ping_encode(k, k, 0, 0)
    if kind == 1:
        return mav.mission_request_list_encode(target_system, target_component, 0)
    return mav.command_long_encode(target_system, target_component, 512, 0, 242, 0, 0, 0, 0, 0, 0)


def _replan_request(mav: Any, request_id: int) -> Any:
    return mav.replan_request_encode(
        GCS_SYSTEM_ID, GCS_COMPONENT_ID, request_id & 0xFFFF, 200000, 473977420, 85455940,
        518.0, 3, 900.0, 150.0, 20.0, 15.0, 30.0, 3.0, 1, 0.25, 0.5, -0.3, 1.0, 0.0)


def mixed_pool(seed: int, size: int = 3000) -> list[bytes]:
    """Datagrams of the mixed flood: a third garbage, unsigned frames, wrongly signed frames."""
    rng = random.Random(seed)
    unsigned = _mav(1, AGENT_COMPONENT_ID, None, 0)
    wrong = _mav(1, AGENT_COMPONENT_ID, WRONG_KEY, 60)
    pool: list[bytes] = []
    for k in range(size):
        choice = k % 3
        if choice == 0:
            pool.append(rng.randbytes(rng.randint(20, 1500)))
            continue
        mav = unsigned if choice == 1 else wrong
        j = rng.randrange(5)
        if j == 0:
            msg = mav.heartbeat_encode(18, 8, 0, 0, 4)
        elif j == 4:
            msg = _replan_request(mav, rng.randrange(1 << 16))
        else:
            msg = answer_drawing(mav, 1, 1, j)
        pool.append(_packed(mav, msg))
    return pool


def _flood_process(port: int, rate_hz: float, duration_s: float, seed: int,
                   achieved: Any = None, started: Any = None) -> None:
    """Paced mixed datagrams at 127.0.0.1:``port`` (a separate process: its own core time);
    ``achieved`` (a shared double) gets the rate actually sent, frames/s; ``started`` (an event)
    is set as the first datagram goes."""
    pool = mixed_pool(seed)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setblocking(False)
    if started is not None:
        started.set()
    start = time.perf_counter()
    sent = 0
    while (now := time.perf_counter() - start) < duration_s:
        due = int(now * rate_hz)
        while sent < due:
            try:
                sock.sendto(pool[sent % len(pool)], ("127.0.0.1", port))
            except (BlockingIOError, ConnectionRefusedError):
                pass
            sent += 1
        time.sleep(0.0005)
    sock.close()
    if achieved is not None:
        achieved.value = sent / max(time.perf_counter() - start, 1e-9)


def _burst_process(port: int, seed: int, started: Any = None) -> None:
    rng = random.Random(seed)
    blobs = [rng.randbytes(BURST_BYTES) for _ in range(BURST_DATAGRAMS)]
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    if started is not None:
        started.set()
    gap_s = BURST_S / BURST_DATAGRAMS
    for blob in blobs:
        try:
            sock.sendto(blob, ("127.0.0.1", port))
        except (BlockingIOError, ConnectionRefusedError):
            pass
        time.sleep(gap_s)
    sock.close()


@dataclass
class Flood:
    process: multiprocessing.process.BaseProcess
    achieved: Any  # multiprocessing.Value("d"): frames/s actually sent (mixed floods)

    def join(self, timeout_s: float) -> float:
        """Wait for the flood to end; the rate it achieved (0 for a burst)."""
        self.process.join(timeout_s)
        return float(self.achieved.value)


def start_flood(port: int, *, kind: str, rate_hz: float = MIXED_RATE_HZ, duration_s: float = 10.0,
                seed: int = 1) -> Flood:
    """The flood running in its own process; returns once its first datagram goes."""
    ctx = multiprocessing.get_context("spawn")
    achieved, started = ctx.Value("d", 0.0), ctx.Event()
    if kind == "burst":
        proc = ctx.Process(target=_burst_process, args=(port, seed, started), daemon=True)
    else:
        proc = ctx.Process(target=_flood_process,
                           args=(port, rate_hz, duration_s, seed, achieved, started), daemon=True)
    proc.start()
    started.wait(60.0)
    return Flood(process=proc, achieved=achieved)


# --- the prober ----------------------------------------------------------------------------------

@dataclass
class Probe:
    target: str
    sent_s: float
    answered_s: float | None = None

    @property
    def latency_s(self) -> float | None:
        return None if self.answered_s is None else self.answered_s - self.sent_s


class Prober:
    """Signed questions to both services every 0.5 s; the time to each answer."""

    def __init__(self, *, gcs_port: int, agent_port: int) -> None:
        self.gcs = ("127.0.0.1", gcs_port)
        self.agent = ("127.0.0.1", agent_port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.02)
        self._autopilot = _mav(PROBER_VEHICLE, 1, KEY, 41)
        self._agent_id = _mav(PROBER_VEHICLE, AGENT_COMPONENT_ID, KEY, 42)
        self._gcs_id = _mav(GCS_SYSTEM_ID, GCS_COMPONENT_ID, KEY, 43)
        self.probes: dict[tuple[str, int], Probe] = {}
        self._next_id = random.Random().randrange(1000, 30000)
        self._lock = threading.Lock()
        self._probing = threading.Event()
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._send_loop, daemon=True),
                         threading.Thread(target=self._receive_loop, daemon=True)]
        for t in self._threads:
            t.start()

    def _send(self, to: tuple[str, int], buf: bytes) -> None:
        try:
            self.sock.sendto(buf, to)
        except OSError:
            pass

    def _send_loop(self) -> None:
        next_beat = 0.0
        while not self._stop.is_set():
            now = time.monotonic()
            if now >= next_beat:  # vehicle 2's autopilot, so the daemon knows the vehicle
                self._send(self.gcs, _packed(self._autopilot, self._autopilot.heartbeat_encode(
                    2, 12, 0, 0, 4)))
                next_beat = now + 0.5
            if self._probing.is_set():
                self._probe(now)
            self._stop.wait(PROBE_EVERY_S)

    def _probe(self, now: float) -> None:
        """A new probe to each service, and every unanswered one again (re-signed, as a
        requester retries: a datagram lost to a full socket buffer is not a deaf service)."""
        with self._lock:
            self._next_id += 1
            rid = self._next_id
            self.probes[("gcs", rid)] = Probe(target="gcs", sent_s=now)
            self.probes[("agent", rid)] = Probe(target="agent", sent_s=now)
            due = [k for k, p in self.probes.items()
                   if p.answered_s is None and now - p.sent_s <= ANSWER_LIMIT_S]
        for target, probe_id in due:
            if target == "gcs":
                self._send(self.gcs, _packed(self._agent_id,
                                             _replan_request(self._agent_id, probe_id)))
            else:
                # Half of a 40-leg budget with a CRC32 of its own: acknowledged, never complete.
                self._send(self.agent, _packed(self._gcs_id, self._gcs_id.leg_budgets_encode(
                    1, AGENT_COMPONENT_ID, probe_id, 40, 0, 20, 0.08, [1.0] * 20, [0.1] * 20)))

    def _receive_loop(self) -> None:
        parser = new_parser()
        while not self._stop.is_set():
            try:
                data = self.sock.recv(65535)
            except (TimeoutError, OSError):
                continue
            now = time.monotonic()
            for msg in parse_datagram(parser, data):
                kind = msg.get_type()
                key: tuple[str, int] | None = None
                if kind == "REPLAN_STATUS" and msg.target_system == PROBER_VEHICLE:
                    key = ("gcs", int(msg.request_id))
                elif kind == "LEG_BUDGETS_ACK":
                    key = ("agent", int(msg.mission_crc32))
                with self._lock:
                    probe = self.probes.get(key) if key else None
                    if probe is not None and probe.answered_s is None:
                        probe.answered_s = now

    @contextmanager
    def probing(self) -> Iterator[list[Probe]]:
        """Probe while inside; the probes sent meanwhile (answers may come up to 2.5 s later)."""
        with self._lock:
            before = set(self.probes)
        self._probing.set()
        try:
            yield_list: list[Probe] = []
            yield yield_list
        finally:
            self._probing.clear()
            time.sleep(ANSWER_LIMIT_S + 0.2)
            with self._lock:
                yield_list.extend(p for k, p in self.probes.items() if k not in before)

    def close(self) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(2)
        self.sock.close()


def probe_summary(probes: list[Probe], target: str) -> dict[str, Any]:
    mine = [p for p in probes if p.target == target]
    lat = [p.latency_s for p in mine if p.latency_s is not None]
    on_time = sum(1 for x in lat if x <= ANSWER_LIMIT_S)
    return {"probes": len(mine), "answered": len(lat), "on_time": on_time,
            "median_s": round(statistics.median(lat), 4) if lat else None,
            "max_s": round(max(lat), 4) if lat else None,
            "all_on_time": bool(mine) and on_time == len(mine)}


# --- the stack -----------------------------------------------------------------------------------

@dataclass
class Stack:
    procs: Procs
    sim: Proc
    agent: Proc
    serve: Proc
    ports: dict[str, int]
    started_s: float = 0.0
    prober: Prober | None = None

    def pid(self, name: str) -> int:
        return {"gcs": self.serve, "agent": self.agent, "sim": self.sim}[name].popen.pid


@contextmanager
def stack(tmp: Path) -> Iterator[Stack]:
    """Simulator, agent, upload, daemon; signed; the vehicle not yet started."""
    ports = {name: free_udp_port() for name in ("gcs", "agent", "operator", "sim")}
    keyf = str(key_file(tmp))
    state = str(tmp / "state")
    procs = Procs(tmp)
    try:
        sim = procs.start("sim", [
            "mavlink_sim", "run", "--scenario", "default", "--speedup", str(SPEEDUP),
            "--link", f"udpout:127.0.0.1:{ports['gcs']}",
            "--link", f"udpout:127.0.0.1:{ports['agent']}",
            "--link", f"udpout:127.0.0.1:{ports['operator']}",
            "--link", f"udpin:127.0.0.1:{ports['sim']}", "--signing-key-file", keyf])
        sim.wait_line(r"ready", 30.0)
        agent = procs.start("agent", ["onboard.cli", "run", "--connect",
                                      f"udpin:127.0.0.1:{ports['agent']}", "--scenario",
                                      "default", "--plain"],
                            env={"UAV_REPLAN_SIGNING_KEY": PASSPHRASE})
        agent.wait_line(r"event=agent_ready", 30.0)
        procs.run("upload", ["gcs", "upload", "--scenario", "default", "--connect",
                             f"udpin:127.0.0.1:{ports['gcs']}", "--json", "--state-dir", state,
                             "--signing-key-file", keyf], timeout_s=90.0)
        serve = procs.start("serve", [
            "gcs", "serve", "--connect", f"udpin:127.0.0.1:{ports['gcs']}", "--plain",
            "--scenario", "default", "--state-dir", state, "--workers", "1",
            "--signing-key-file", keyf])
        serve.wait_line(r"event=vehicle_seen sysid=1", 60.0)
        s = Stack(procs=procs, sim=sim, agent=agent, serve=serve, ports=ports)
        s.prober = Prober(gcs_port=ports["gcs"], agent_port=ports["agent"])
        yield s
    finally:
        if "s" in locals() and s.prober is not None:
            s.prober.close()
        procs.stop_all()


def take_off(s: Stack) -> None:
    s.procs.run("start", ["gcs", "start", "--connect", f"udpin:127.0.0.1:{s.ports['operator']}",
                          "--json"], env={"UAV_REPLAN_SIGNING_KEY": PASSPHRASE})
    s.started_s = time.time()


def _log_time(line: str) -> float | None:
    m = LOG_TIME.match(line)
    if m is None:
        return None
    return time.mktime(time.strptime(m[1], "%Y-%m-%d %H:%M:%S")) + int(m[2]) / 1000.0


def flight_outcome(s: Stack, *, wait_s: float = 40.0) -> dict[str, Any]:
    """The real replan of the flight, from the agent's and the daemon's logs."""
    deadline = time.monotonic() + wait_s
    resumed = fallback = None
    while time.monotonic() < deadline:
        text = s.agent.text()
        resumed = re.search(r"^.*event=decision action=resume.*$", text, re.M)
        fallback = re.search(r"^.*event=decision action=(rtl|land).*$", text, re.M)
        if resumed or fallback:
            break
        time.sleep(0.2)
    text = s.agent.text()
    sent = re.search(r"^.*event=replan_request_sent request=(\d+).*$", text, re.M)
    latency = None
    if sent is not None:
        done = re.search(rf"^.*event=replan_status request={sent[1]} state="
                         r"(uploaded|no_plan|refused).*$", text, re.M)
        t0, t1 = _log_time(sent[0]), _log_time(done[0]) if done else None
        latency = round(t1 - t0, 3) if t0 is not None and t1 is not None else None
    lost = [ln for ln in s.serve.text().splitlines() if "event=vehicle_lost" in ln
            and "sysid=1 " in ln + " "]
    return {"requested": sent is not None, "request_to_status_s": latency,
            "resumed": resumed is not None, "fallback": fallback[1] if fallback else None,
            "vehicle_lost": len(lost)}


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of a process and its threads (Linux /proc)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return float("nan")
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


# --- the rows ------------------------------------------------------------------------------------

@dataclass
class FloodRow:
    target: str
    attack: str
    offered: str
    gcs: dict[str, Any] = field(default_factory=dict)
    agent: dict[str, Any] = field(default_factory=dict)
    flight: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        f = self.flight
        return (self.gcs.get("all_on_time", False) and self.agent.get("all_on_time", False)
                and f.get("vehicle_lost", 1) == 0 and f.get("resumed", False)
                and (f.get("request_to_status_s") or 99.0) <= ANSWER_LIMIT_S)


def flood_row(tmp: Path, *, target: str, attack: str, flood_s: float, seed: int) -> FloodRow:
    with stack(tmp) as s:
        assert s.prober is not None
        port = s.ports[target]
        take_off(s)
        if attack == "burst":
            s.agent.wait_line(r"event=decision action=hold_and_request_replan", 60.0)
            flood = start_flood(port, kind="burst", seed=seed)
            with s.prober.probing() as probes:
                flood.join(10)
                time.sleep(3.0)
            offered = f"{BURST_DATAGRAMS} x {BURST_BYTES // 1000} KB in {BURST_S} s"
        else:
            time.sleep(5.0)
            flood = start_flood(port, kind="mixed", duration_s=flood_s, seed=seed)
            with s.prober.probing() as probes:
                achieved = flood.join(flood_s + 10)
            offered = f"{achieved:,.0f} frames/s for {flood_s:g} s"
        flight = flight_outcome(s)
        return FloodRow(target=target, attack=attack, offered=offered,
                        gcs=probe_summary(probes, "gcs"), agent=probe_summary(probes, "agent"),
                        flight=flight)


def ramp(tmp: Path, *, rates: list[int], step_s: float, seed: int) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    with stack(tmp) as s:
        assert s.prober is not None
        for target in ("gcs", "agent"):
            for rate in rates:
                flood = start_flood(s.ports[target], kind="mixed", rate_hz=rate,
                                    duration_s=step_s, seed=seed)
                cpu0, t0 = _cpu_s(s.pid(target)), time.monotonic()
                with s.prober.probing() as probes:
                    achieved = flood.join(step_s + 10)
                    cpu1, t1 = _cpu_s(s.pid(target)), time.monotonic()
                summary = probe_summary(probes, target)
                rows.append({"target": target, "rate_hz": rate, "step_s": step_s,
                             "achieved_hz": round(achieved),
                             "cpu_share": round((cpu1 - cpu0) / (t1 - t0), 2), **summary})
                print(f"  ramp {target} {rate}/s: {summary}", file=sys.stderr)
    return rows


def _collect(sock: socket.socket, seconds: float) -> int:
    sock.settimeout(0.05)
    got = 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            got += len(sock.recv(65535))
        except (TimeoutError, OSError):
            continue
    return got


def amplification(tmp: Path, *, frames: int) -> list[dict[str, Any]]:
    """Bytes back per byte sent by senders that never authenticate, at each service's udpin."""
    rows: list[dict[str, Any]] = []
    with stack(tmp) as s:
        targets = {"gcs": (s.ports["gcs"], 1, 1), "agent": (s.ports["agent"], 1, 1),
                   "sim": (s.ports["sim"], 1, 1)}
        for name, (port, tsys, tcomp) in targets.items():
            # The last row is the control: a sender signing with the key is answered.
            for how, key in (("unsigned", None), ("wrong key", WRONG_KEY),
                             ("control: signed with the key", KEY)):
                sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                sock.bind(("127.0.0.1", 0))
                mav = _mav(GCS_SYSTEM_ID, GCS_COMPONENT_ID, key, 70)
                sent = 0
                for k in range(frames):
                    buf = _packed(mav, answer_drawing(mav, tsys, tcomp, k))
                    sock.sendto(buf, ("127.0.0.1", port))
                    sent += len(buf)
                    if k % 100 == 99:
                        time.sleep(0.01)
                back = _collect(sock, 2.0)
                sock.close()
                rows.append({"target": name, "frames": f"{how} PING/MISSION_REQUEST_LIST/"
                             "COMMAND_LONG", "sent_bytes": sent, "received_bytes": back,
                             "ratio": round(back / sent, 4)})
            socks = []
            sent = 0
            for k in range(100):  # one datagram each, then listen: do they join the peer set?
                sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                sock.bind(("127.0.0.1", 0))
                sock.setblocking(False)
                mav = _mav(77, 77, None, 0)
                buf = _packed(mav, mav.heartbeat_encode(6, 8, 0, 0, 4))
                sock.sendto(buf, ("127.0.0.1", port))
                sent += len(buf)
                socks.append(sock)
            time.sleep(3.0)
            back = 0
            answered = 0
            for sock in socks:
                got = 0
                while True:
                    try:
                        got += len(sock.recv(65535))
                    except (BlockingIOError, OSError):
                        break
                back += got
                answered += got > 0
                sock.close()
            rows.append({"target": name, "frames": "100 one-datagram senders (HEARTBEAT 77/77)",
                         "sent_bytes": sent, "received_bytes": back,
                         "ratio": round(back / sent, 4), "senders_answered": answered})
    return rows


# --- report --------------------------------------------------------------------------------------

def _fmt(x: Any) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "NO"
    return f"{x:g}" if isinstance(x, float) else str(x)


def print_tables(result: dict[str, Any], out: Callable[[str], None] = print) -> None:
    out(f"answer limit: planner deadline {DEADLINE_S} s + 1 s = {ANSWER_LIMIT_S} s")
    out("| flood at | attack | offered | GCS probes on time | GCS median / max s | "
        "agent probes on time | agent median / max s | replan request to status s | resumed | "
        "vehicle_lost | ok |")
    out("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in result["floods"]:
        g, a, f = r["gcs"], r["agent"], r["flight"]
        out(f"| {r['target']} | {r['attack']} | {r['offered']} | {g['on_time']}/{g['probes']} | "
            f"{_fmt(g['median_s'])} / {_fmt(g['max_s'])} | {a['on_time']}/{a['probes']} | "
            f"{_fmt(a['median_s'])} / {_fmt(a['max_s'])} | {_fmt(f['request_to_status_s'])} | "
            f"{_fmt(f['resumed'])} | {f['vehicle_lost']} | {_fmt(r['ok'])} |")
    if result.get("ramp"):
        out("")
        out("| service | asked frames/s | sent frames/s | probes on time | median / max s "
            "| CPU share |")
        out("|---|---|---|---|---|---|")
        for r in result["ramp"]:
            out(f"| {r['target']} | {r['rate_hz']} | {r['achieved_hz']} | "
                f"{r['on_time']}/{r['probes']} | "
                f"{_fmt(r['median_s'])} / {_fmt(r['max_s'])} | {r['cpu_share']} |")
        for target, best in result["sustained_hz"].items():
            out(f"{target}: every probe on time up to {_fmt(best)} frames/s sent")
    if result.get("amplification"):
        out("")
        out("| service | frames sent | bytes in | bytes out "
            "| out per in | senders answered |")
        out("|---|---|---|---|---|---|")
        for r in result["amplification"]:
            out(f"| {r['target']} | {r['frames']} | {r['sent_bytes']} | {r['received_bytes']} | "
                f"{r['ratio']} | {_fmt(r.get('senders_answered'))} |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flood-s", type=float, default=10.0, help="length of the mixed flood")
    ap.add_argument("--rates", default="2000,5000,10000,20000,40000",
                    help="offered frames/s of the ramp, comma-separated")
    ap.add_argument("--step-s", type=float, default=3.0, help="length of each ramp step")
    ap.add_argument("--amplification-frames", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--skip-ramp", action="store_true")
    ap.add_argument("--skip-floods", action="store_true")
    ap.add_argument("--skip-amplification", action="store_true")
    ap.add_argument("--out", type=Path, default=Path("out"))
    ap.add_argument("--logs", type=Path, default=None,
                    help="keep every process's log here (default: a temporary directory)")
    ap.add_argument("--only", default="gcs:burst,gcs:mixed,agent:burst,agent:mixed",
                    help="the flood rows to run, TARGET:ATTACK comma-separated")
    args = ap.parse_args(argv)
    rates = [int(r) for r in args.rates.split(",") if r.strip()]
    started = time.monotonic()
    result: dict[str, Any] = {"floods": [], "ramp": [], "sustained_hz": {}, "amplification": []}
    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir) if args.logs is None else args.logs
        tmp.mkdir(parents=True, exist_ok=True)
        if not args.skip_floods:
            rows = [tuple(r.split(":")) for r in args.only.split(",") if r.strip()]
            for k, (target, attack) in enumerate(rows):
                run_dir = tmp / f"flood{k}"
                run_dir.mkdir(exist_ok=True)
                row = flood_row(run_dir, target=target, attack=attack, flood_s=args.flood_s,
                                seed=args.seed + k)
                result["floods"].append({**asdict(row), "ok": row.ok})
                print(f"  {target} {attack}: ok={row.ok} {row.flight}", file=sys.stderr)
        if not args.skip_ramp:
            run_dir = tmp / "ramp"
            run_dir.mkdir(exist_ok=True)
            result["ramp"] = ramp(run_dir, rates=rates, step_s=args.step_s, seed=args.seed)
            for target in ("gcs", "agent"):
                best = None
                for r in (r for r in result["ramp"] if r["target"] == target):
                    if not r["all_on_time"]:
                        break
                    best = r["achieved_hz"]
                result["sustained_hz"][target] = best
        if not args.skip_amplification:
            run_dir = tmp / "amplification"
            run_dir.mkdir(exist_ok=True)
            result["amplification"] = amplification(run_dir, frames=args.amplification_frames)
    print_tables(result)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "bench_flood.json"
    path.write_text(json.dumps({
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "load_avg": os.getloadavg()},
        "settings": {"flood_s": args.flood_s, "rates": rates, "step_s": args.step_s,
                     "answer_limit_s": ANSWER_LIMIT_S, "seed": args.seed},
        **result}, indent=1))
    print(f"wrote {path} ({time.monotonic() - started:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
