"""Fuzzing the GCS daemon and the onboard agent with valid-CRC (and, with a key, validly signed)
MAVLink 2 frames whose payloads are mutated, for the message types each one consumes.

Two ways in, the same running service behind them:
- ``via="inject"`` (the bulk, fast): frames are handed to the service link's own receive path
  (the link's drain -> its framing and pymavlink's decode with our dialect and signing
  verifier -> the service's handlers) by replacing only the socket read; the service runs on
  its event loop with its real fake peers on UDP.
- ``via="udp"``: frames are sent from a UDP socket on 127.0.0.1 to the service's port.

After the fuzz each target must still be alive and still do its job: the GCS plans and uploads a
real request; the agent still follows the vehicle clock, holds the vehicle's mission and answers
LEG_BUDGETS. ``FuzzReport`` counts inputs, what reached the handlers, logged refusals, crashes
(an exception that escaped a handler, a dead task) and hangs (a batch or the check overran).
Used by tests/hardening/test_fuzz_*.py and bench/bench_fuzz.py.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import hashlib
import logging
import math
import random
import re
import socket
import struct
import time
from collections import Counter, deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gcs.daemon import DaemonSettings, GcsDaemon
from gcs.link import Dispatcher, MavLink, Router
from missions.mavlink.replan import ReplanState
from gcs.services.original import prepare
from missions.plan_items import original_mission
from gcs.services.situation import PlanSettings
from gcs.services.store import MissionStore
from missions.items import Flavour, ItemRow
from missions.loader import load_scenario
from missions.mavlink import uav_replan_dialect as d
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.signing import SigningKey, secure_link
from onboard.agent import AgentEvent, OnboardAgent
from onboard.config import AgentConfig
from onboard.link.vehicle import MavlinkVehicleLink
from tests.gcs.fakes import FakeAgent
from tests.gcs.fakes import FakeVehicle as GcsFakeVehicle
from tests.gcs.fakes import free_udp_port, wait_until
from tests.gcs.test_daemon import hover_request, seq_after, upload_original
from tests.onboard.integration.wire import FakeVehicle as AgentFakeVehicle

GCS = (GCS_SYSTEM_ID, GCS_COMPONENT_ID)
GCS_TYPES = ("REPLAN_REQUEST", "HEARTBEAT", "GLOBAL_POSITION_INT", "SYS_STATUS",
             "MISSION_CURRENT", "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK",
             "MISSION_COUNT", "MISSION_ITEM_INT", "LEG_BUDGETS_ACK", "COMMAND_ACK",
             "REPLAN_STATUS", "STATUSTEXT")
AGENT_TYPES = ("REPLAN_STATUS", "LEG_BUDGETS", "HEARTBEAT", "SYSTEM_TIME", "HOME_POSITION",
               "GLOBAL_POSITION_INT", "LOCAL_POSITION_NED", "ATTITUDE", "VFR_HUD",
               "MISSION_CURRENT", "SYS_STATUS", "BATTERY_STATUS", "COMMAND_ACK",
               "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ACK", "MISSION_REQUEST_INT",
               "REPLAN_REQUEST", "EXTENDED_SYS_STATE")
FUZZ_LINK_ID = 99  # the fuzzer's own signing stream, never a genuine peer's
HANG_S = 2.0  # one batch of frames handled for longer than this is a hang
BATCH = 50
_INT_RANGES = {"b": (-128, 127), "B": (0, 255), "h": (-32768, 32767), "H": (0, 65535),
               "i": (-2**31, 2**31 - 1), "I": (0, 2**32 - 1), "q": (-2**63, 2**63 - 1),
               "Q": (0, 2**64 - 1)}
_FLOAT_EDGES = (0.0, -0.0, math.nan, math.inf, -math.inf, 3.4e38, -3.4e38, 1e-45, 1.0, -1.0)
_EPOCH_2015 = 1420070400.0
_VALUE = re.compile(r"-?\d[\d.]*(?:e[-+]?\d+)?|nan|inf")


@dataclass(frozen=True, slots=True, kw_only=True)
class _Field:
    name: str
    code: str
    count: int


def _layout(msg_id: int) -> tuple[_Field, ...]:
    cls = d.mavlink_map[msg_id]
    tokens = re.findall(r"(\d*)([a-zA-Z])", cls.unpacker.format.lstrip("<"))
    if len(tokens) != len(cls.ordered_fieldnames):
        raise ValueError(f"message id {msg_id}: format {cls.unpacker.format!r} does not match "
                         f"{len(cls.ordered_fieldnames)} fields")
    return tuple(_Field(name=n, code=c, count=int(k or 1))
                 for n, (k, c) in zip(cls.ordered_fieldnames, tokens))


class FrameFuzzer:
    """Mutated frames for ``types``, from ``sources`` (mostly) to ``target`` (mostly).

    Payload kinds: typed (each field an edge or a random value of its type), raw random bytes,
    truncated, over-long. With ``key`` every frame is signed on the fuzzer's own stream, and a
    few get a broken signature or a replayed timestamp (refusals the verifier must make).
    """

    def __init__(self, rng: random.Random, *, types: Sequence[str],
                 sources: Sequence[tuple[int, int]], target: tuple[int, int],
                 key: SigningKey | None = None) -> None:
        self._rng = rng
        self._types = [(n, getattr(d, f"MAVLINK_MSG_ID_{n}")) for n in types]
        self._layouts = {mid: _layout(mid) for _, mid in self._types}
        self._sources = list(sources)
        self._target = target
        self._key = key
        self._seq = 0
        self._stamp = int((time.time() - _EPOCH_2015) * 100_000)

    def _value(self, code: str) -> Any:
        rng = self._rng
        if code in "fd":
            if rng.random() < 0.5:
                return rng.choice(_FLOAT_EDGES)
            return rng.choice((rng.uniform(-1.0, 1.0), rng.uniform(-1e4, 1e4),
                               rng.gauss(0.0, 1e7)))
        lo, hi = _INT_RANGES[code]
        roll = rng.random()
        if roll < 0.2:
            return rng.choice((0, 1, lo, hi, max(lo, -1)))
        if roll < 0.5:
            return rng.randint(max(lo, 0), min(hi, 1000))
        return rng.randint(lo, hi)

    def _typed(self, msg_id: int) -> bytes:
        rng = self._rng
        parts: list[Any] = []
        for f in self._layouts[msg_id]:
            if f.code == "s":
                parts.append(rng.randbytes(f.count))
                continue
            values = [self._value(f.code) for _ in range(f.count)]
            if f.name == "target_system" and rng.random() < 0.8:
                values = [rng.choice((self._target[0], 0))]
            elif f.name == "target_component" and rng.random() < 0.8:
                values = [rng.choice((self._target[1], 0))]
            elif f.name == "mission_type" and rng.random() < 0.7:
                values = [0]
            parts.extend(values)
        return struct.pack(d.mavlink_map[msg_id].unpacker.format, *parts)

    def payload(self, msg_id: int) -> bytes:
        rng = self._rng
        size = d.mavlink_map[msg_id].unpacker.size
        roll = rng.random()
        if roll < 0.65:
            return self._typed(msg_id)
        if roll < 0.8:
            return rng.randbytes(size)
        if roll < 0.92:
            return self._typed(msg_id)[:rng.randint(1, size)]
        return self._typed(msg_id) + rng.randbytes(rng.randint(1, 40))

    def frame(self) -> bytes:
        rng = self._rng
        name, msg_id = rng.choice(self._types)
        payload = self.payload(msg_id)[:255]
        if rng.random() < 0.9:
            system, component = rng.choice(self._sources)
        else:
            system, component = rng.randint(0, 255), rng.randint(0, 255)
        self._seq = (self._seq + 1) & 0xFF
        incompat = 1 if self._key is not None else 0
        header = struct.pack("<BBBBBBBHB", 0xFD, len(payload), incompat, 0, self._seq, system,
                             component, msg_id & 0xFFFF, msg_id >> 16)
        crc = d.x25crc(header[1:] + payload)
        crc.accumulate(struct.pack("B", d.mavlink_map[msg_id].crc_extra))
        body = header + payload + struct.pack("<H", crc.crc)
        if self._key is None:
            return body
        return body + self._signature(body)

    def _signature(self, body: bytes) -> bytes:
        rng = self._rng
        self._stamp = max(self._stamp + 1, int((time.time() - _EPOCH_2015) * 100_000))
        stamp = self._stamp
        if rng.random() < 0.02:
            stamp -= rng.randint(1, 10**9)  # replayed or stale: must be refused
        block = struct.pack("<BQ", FUZZ_LINK_ID, stamp)[:7]
        assert self._key is not None
        sig = hashlib.sha256(self._key.secret + body + block).digest()[:6]
        if rng.random() < 0.02:
            sig = bytes([sig[0] ^ 0x5A]) + sig[1:]  # a bad signature: must be refused
        return block + sig

    def frames(self, count: int) -> Iterator[bytes]:
        for _ in range(count):
            yield self.frame()


class _InjectingPort:
    """A listening link's socket, whose ``recvfrom`` (what MavConnection reads a udpin link
    with) hands out the injector's queue first, as datagrams from ``INJECTED_FROM``."""

    def __init__(self, port: Any, injector: Injector) -> None:
        self._port = port
        self._injector = injector

    def recvfrom(self, n: int) -> tuple[bytes, tuple[str, int]]:
        frame = self._injector.pop()
        if frame is not None:
            return frame, INJECTED_FROM
        return self._port.recvfrom(n)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._port, name)


INJECTED_FROM = ("127.0.0.1", 9)  # the discard port: answers to injected senders go nowhere


class Injector:
    """Replaces only a pymavlink connection's socket read: queued frames come first, one per
    read (a datagram each). Counts the injected frames the parser or verifier refused (those
    the link never handed to pymavlink's ``post_message``)."""

    def __init__(self, conn: Any) -> None:
        self.queue: deque[bytes] = deque()
        self.injected = 0
        self.accepted = 0
        self._recv = conn.recv
        self._post_message = conn.post_message
        self._from_queue = False
        conn.recv = self._next
        conn.post_message = self._posted
        if getattr(conn, "udp_server", False):
            conn.port = _InjectingPort(conn.port, self)

    def pop(self) -> bytes | None:
        """The next queued frame (counted as injected), or None when the queue is empty."""
        self._from_queue = bool(self.queue)
        if not self._from_queue:
            return None
        self.injected += 1
        return self.queue.popleft()

    @property
    def refused(self) -> int:
        return self.injected - self.accepted

    def _next(self, n: int | None = None) -> Any:
        frame = self.pop()
        if frame is not None:
            return frame
        return self._recv() if n is None else self._recv(n)

    def _posted(self, msg: Any) -> None:
        if self._from_queue:
            self.accepted += 1
        self._post_message(msg)


class LogTally(logging.Handler):
    """Counts what the services log while fuzzed: refusals (WARNING, or ERROR without a
    traceback), and crashes (any record with a traceback, or from asyncio at ERROR)."""

    def __init__(self) -> None:
        super().__init__(level=logging.WARNING)
        self.refusals: Counter[str] = Counter()
        self.crashes: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        crash = record.exc_info is not None or (record.name == "asyncio"
                                                and record.levelno >= logging.ERROR)
        if crash:
            if len(self.crashes) < 20:
                self.crashes.append(self.format(record)[-2000:])
            else:
                self.crashes.append(record.getMessage()[:200])
            return
        text = record.getMessage()
        # The template, not the value: "event=x field=..." up to the first value.
        template = _VALUE.sub("#", text)[:140]
        key = f"{record.name}: {template}"
        self.refusals[key] += 1


@contextlib.contextmanager
def tally_logs() -> Iterator[LogTally]:
    tally = LogTally()
    root = logging.getLogger()
    old = root.level
    root.addHandler(tally)
    root.setLevel(min(old, logging.WARNING) if old else logging.WARNING)
    try:
        yield tally
    finally:
        root.removeHandler(tally)
        root.setLevel(old)


@dataclass
class FuzzReport:
    target: str
    via: str
    signed: bool
    inputs: int = 0
    reached_handlers: int | None = None  # injected frames decoded and handed on (inject only)
    refused_at_link: int | None = None  # the parser or the signing verifier dropped it
    refusals_logged: int = 0
    crashes: int = 0
    hangs: int = 0
    fuzz_s: float = 0.0
    rate_per_s: float = 0.0
    max_batch_s: float = 0.0
    alive: bool = False  # the service's task still runs and its loop answers
    still_serving: bool = False  # it still does its job (see the module docstring)
    telemetry_fresh: bool | None = None  # agent: samples still follow the vehicle clock
    check: str = ""
    refusal_kinds: dict[str, int] = field(default_factory=dict)
    crash_samples: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return (self.crashes == 0 and self.hangs == 0 and self.alive and self.still_serving
                and self.telemetry_fresh is not False)


def _finish(report: FuzzReport, tally: LogTally, injector: Injector) -> None:
    if report.via == "inject":
        report.reached_handlers = injector.injected - injector.refused
        report.refused_at_link = injector.refused
    report.refusals_logged = sum(tally.refusals.values())
    report.refusal_kinds = dict(tally.refusals.most_common(25))
    report.crashes += len(tally.crashes)
    report.crash_samples = tally.crashes[:5]
    report.rate_per_s = report.inputs / report.fuzz_s if report.fuzz_s > 0 else 0.0


async def _pump(report: FuzzReport, frames: Iterator[bytes], *, via: str, injector: Injector,
                drain: Callable[[], Any], port: int, alive: Callable[[], bool],
                progress: Callable[[int], None] | None = None) -> None:
    """Feed the frames in batches; a batch that takes longer than HANG_S is a hang."""
    loop = asyncio.get_running_loop()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    t0 = loop.time()
    try:
        batch: list[bytes] = []
        for frame in frames:
            batch.append(frame)
            if len(batch) < BATCH:
                continue
            await _one_batch(report, batch, via=via, injector=injector, drain=drain,
                             sock=sock, port=port)
            batch = []
            if not alive():
                report.crashes += 1
                break
            if progress is not None and report.inputs % 10_000 == 0:
                progress(report.inputs)
        if batch and alive():
            await _one_batch(report, batch, via=via, injector=injector, drain=drain,
                             sock=sock, port=port)
    finally:
        sock.close()
        report.fuzz_s = loop.time() - t0


async def _one_batch(report: FuzzReport, batch: list[bytes], *, via: str, injector: Injector,
                     drain: Callable[[], Any], sock: socket.socket, port: int) -> None:
    started = time.monotonic()
    if via == "inject":
        injector.queue.extend(batch)
        while injector.queue:
            drain()
    else:
        for frame in batch:
            sock.sendto(frame, ("127.0.0.1", port))
    report.inputs += len(batch)
    await asyncio.sleep(0 if via == "inject" else 0.004)  # the services' tasks run here
    took = time.monotonic() - started
    report.max_batch_s = max(report.max_batch_s, took)
    if took > HANG_S:
        report.hangs += 1


def _stack(task: asyncio.Task[Any]) -> str:
    frames = task.get_stack(limit=8)
    return " <- ".join(f"{f.f_code.co_filename.rsplit('/', 2)[-1]}:{f.f_lineno}" for f in frames)


# --- the GCS daemon ----------------------------------------------------------------------------
async def fuzz_gcs(*, inputs: int, seed: int, executor: Executor, state_dir: Path,
                   key: SigningKey | None = None, via: str = "inject",
                   progress: Callable[[int], None] | None = None) -> FuzzReport:
    """A GcsDaemon (one udpin link, a fake vehicle with its original mission, a fake agent),
    fuzzed; then a real request must be planned and uploaded within 10 s."""
    scenario = load_scenario("default")
    report = FuzzReport(target="gcs", via=via, signed=key is not None)
    port = free_udp_port()
    dispatcher = Dispatcher()
    link = MavLink(f"udpin:127.0.0.1:{port}", dispatcher=dispatcher, source_system=GCS_SYSTEM_ID,
                   source_component=GCS_COMPONENT_ID, signing_key=key, link_id=1)
    router = Router([link], dispatcher)
    store = MissionStore(state_dir)
    daemon = GcsDaemon(router=router, scenario=scenario, plan_settings=PlanSettings(),
                       executor=executor, store=store,
                       settings=DaemonSettings(heartbeat_period_s=0.2))
    vehicle, agent = GcsFakeVehicle(port), FakeAgent(port)
    if key is not None:
        for n, peer in enumerate((vehicle, agent)):
            secure_link(peer.conn, key, policy="require_signed", link_id=30 + n)
    fuzzer = FrameFuzzer(random.Random(seed), types=GCS_TYPES,
                         sources=[(1, 1), (1, AGENT_COMPONENT_ID), (2, 1), GCS], target=GCS,
                         key=key)
    injector = Injector(link.conn)
    seq = seq_after(scenario, Flavour.PX4, 3)
    with tally_logs() as tally:
        vehicle.start()
        agent.start()
        task = asyncio.create_task(daemon.run())
        try:
            await daemon.started.wait()
            await upload_original(daemon, scenario, system_id=1, flavour=Flavour.PX4,
                                  store=store)
            await _pump(report, fuzzer.frames(inputs), via=via, injector=injector,
                        drain=link.drain, port=port, alive=lambda: not task.done(),
                        progress=progress)
            report.alive = not task.done()
            report.still_serving, report.check = await _gcs_still_serves(
                daemon, task, agent, scenario=scenario, store=store, next_seq=seq)
            if not report.still_serving and "timed out" in report.check:
                report.hangs += 1
        finally:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await task
            router.close()
            vehicle.stop()
            agent.stop()
    _finish(report, tally, injector)
    return report


async def _gcs_still_serves(daemon: GcsDaemon, task: asyncio.Task[None], agent: FakeAgent, *,
                            scenario: Any, store: MissionStore, next_seq: int) -> tuple[bool, str]:
    if task.done():
        return False, f"daemon task ended: {task.exception() if not task.cancelled() else 'cancelled'}"
    # Fuzzed requests that got into planning finish first (a new one would be BUSY), and those
    # still queued are answered: until the daemon has sent no status for a second.
    if not await _quiet(daemon, agent, timeout_s=15.0):
        return False, "timed out: fuzzed requests still in progress after 15 s"
    # Fuzzed requests may have been planned and uploaded: the operator's original goes back.
    await upload_original(daemon, scenario, system_id=1, flavour=Flavour.PX4, store=store)
    last = daemon.book.get(1)
    request_id = ((last.request_id if last else 0) + 1) & 0xFFFF
    sent_s = time.monotonic()
    agent.request(hover_request(scenario, request_id=request_id, next_seq=next_seq))
    if not await wait_until(lambda: agent.final_for(request_id, since_s=sent_s) is not None,
                            timeout_s=10.0):
        return False, f"timed out: no final status for the real request {request_id} in 10 s"
    final = agent.final_for(request_id, since_s=sent_s)
    assert final is not None
    state = ReplanState(final.msg.state)
    if state is not ReplanState.UPLOADED:
        return False, f"real request {request_id}: {state.name} reason {final.msg.reason}"
    return True, (f"real request {request_id} uploaded: {final.msg.item_count} items, "
                  f"crc32 {final.msg.mission_crc32:08x}")


async def _quiet(daemon: GcsDaemon, agent: FakeAgent, *, timeout_s: float) -> bool:
    """No request in progress and no status heard for 1 s, within ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    heard, since = len(agent.statuses), time.monotonic()
    while time.monotonic() < deadline:
        await asyncio.sleep(0.1)
        if len(agent.statuses) != heard or daemon.book.active():
            heard, since = len(agent.statuses), time.monotonic()
        elif time.monotonic() - since >= 1.0:
            return True
    return False


# --- the onboard agent -------------------------------------------------------------------------
def agent_rows() -> tuple[ItemRow, ...]:
    scenario = load_scenario("default")
    prepared = prepare(original_mission(scenario), scenario, Flavour.PX4)
    return prepared.rows


async def fuzz_agent(*, inputs: int, seed: int, key: SigningKey | None = None,
                     via: str = "inject",
                     progress: Callable[[int], None] | None = None) -> FuzzReport:
    """An OnboardAgent on its pymavlink link against a fake PX4 vehicle (telemetry, commands,
    the mission protocol) holding the default mission, fuzzed; then it must still follow the
    vehicle clock, hold the vehicle's mission and acknowledge a LEG_BUDGETS chunk."""
    scenario = load_scenario("default")
    report = FuzzReport(target="agent", via=via, signed=key is not None)
    port = free_udp_port()
    base = AgentConfig.from_scenario(scenario)
    config = dataclasses.replace(
        base, link=dataclasses.replace(base.link, connect=f"udpin:127.0.0.1:{port}", gcs=None))
    link = MavlinkVehicleLink(config.link, series_cells=config.battery.series_cells,
                              signing_key=key)
    rows = agent_rows()
    vehicle = AgentFakeVehicle(port, rows=rows)
    vehicle.cells_v = [3.9] * config.battery.series_cells
    if key is not None:
        secure_link(vehicle.conn, key, policy="require_signed", link_id=31)
    events: list[AgentEvent] = []
    agent = OnboardAgent(link, config, params=scenario.vehicle.planner_params,
                         observer=events.append, ready_timeout_s=10.0)
    fuzzer = FrameFuzzer(random.Random(seed), types=AGENT_TYPES,
                         sources=[(1, 1), GCS, (1, AGENT_COMPONENT_ID), (2, 1)],
                         target=(1, AGENT_COMPONENT_ID), key=key)
    injector = Injector(link.vehicle.conn)
    with tally_logs() as tally:
        tasks = [asyncio.create_task(agent.run()), asyncio.create_task(vehicle.run())]
        try:
            if not await wait_until(lambda: any(e.kind == "ready" for e in events),
                                    timeout_s=10.0):
                raise AssertionError(f"agent not ready: {events}")
            await _pump(report, fuzzer.frames(inputs), via=via, injector=injector,
                        drain=link.vehicle.drain, port=port, alive=lambda: not tasks[0].done(),
                        progress=progress)
            report.alive = not tasks[0].done()
            report.still_serving, report.check = await _agent_still_serves(
                agent, tasks[0], link, port=port, rows=rows, key=key)
            report.telemetry_fresh, fresh = await _agent_telemetry_fresh(agent, link)
            report.check += f"; {fresh}"
            if not report.still_serving and "timed out" in report.check:
                report.hangs += 1
        finally:
            for t in tasks:
                t.cancel()
            _, pending = await asyncio.wait(tasks, timeout=5.0)
            if pending:  # a service that does not stop when cancelled is a hang too
                report.hangs += 1
                report.check += f"; {len(pending)} task(s) still running 5 s after cancel: " + \
                    " | ".join(_stack(t) for t in pending)
            vehicle.close()
    _finish(report, tally, injector)
    return report


async def _agent_still_serves(agent: OnboardAgent, task: asyncio.Task[None],
                              link: MavlinkVehicleLink, *, port: int,
                              rows: tuple[ItemRow, ...],
                              key: SigningKey | None) -> tuple[bool, str]:
    if task.done():
        return False, f"agent task ended: {task.exception() if not task.cancelled() else 'cancelled'}"
    # Fuzzed clocks may have been believed for a moment; the vehicle's own clock wins again.
    await asyncio.sleep(0.3)
    t0 = link.state().time_s
    await asyncio.sleep(0.5)
    t1 = link.state().time_s
    if not (math.isfinite(t1) and 0.0 < t1 - t0 < 5.0):
        return False, f"vehicle clock not followed: {t0} -> {t1}"
    if not await wait_until(lambda: agent.mission is not None and agent.mission.count == len(rows),
                            timeout_s=5.0):
        count = agent.mission.count if agent.mission else None
        return False, f"timed out: the agent holds {count} items, the vehicle {len(rows)}"
    acked = await _leg_budgets_acked(port, key=key)
    if not acked:
        return False, "timed out: no LEG_BUDGETS_ACK within 3 s"
    view = agent.view()
    return True, (f"clock {t0:.1f}->{t1:.1f} s, mission {view.mission_items} items, "
                  f"phase {view.phase}, LEG_BUDGETS acknowledged")


async def _agent_telemetry_fresh(agent: OnboardAgent,
                                 link: MavlinkVehicleLink) -> tuple[bool, str]:
    """Telemetry samples still reach the estimators, stamped with the vehicle's clock."""
    seen = agent.view().sample

    def fresh() -> bool:
        sample = agent.view().sample
        return (sample is not None and sample is not seen
                and abs(sample.time_s - link.state().time_s) < 5.0)

    if await wait_until(fresh, timeout_s=3.0):
        return True, "telemetry samples fresh"
    last = agent.view().sample
    return False, (f"no fresh telemetry sample in 3 s (last at "
                   f"{last.time_s if last else None} s, vehicle clock {link.state().time_s} s)")


async def _leg_budgets_acked(port: int, *, key: SigningKey | None) -> bool:
    from tests.hardening.signed import client

    gcs = client(f"udpout:127.0.0.1:{port}", key=key, link_id=40)
    try:
        loop = asyncio.get_running_loop()
        end = loop.time() + 3.0
        while loop.time() < end:
            gcs.mav.send(d.MAVLink_leg_budgets_message(1, AGENT_COMPONENT_ID, 0x1234, 1, 0, 1, 0.1,
                                                       [10.0] + [0.0] * 19,
                                                       [1.0] + [0.0] * 19))
            await asyncio.sleep(0.2)
            while (msg := gcs.recv_msg()) is not None:
                if msg.get_type() == "LEG_BUDGETS_ACK" and msg.mission_crc32 == 0x1234:
                    return True
        return False
    finally:
        gcs.close()
