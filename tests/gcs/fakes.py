"""A small fake vehicle and a fake onboard agent on loopback, until mavlink_sim serves tests.

Each runs in its own thread with its own pymavlink connection, so the daemon under test shares
nothing with them but UDP. The vehicle serves the mission protocol with the real MissionServer.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import multiprocessing
import os
import socket
import threading
import time
from collections.abc import AsyncIterator, Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

import pytest  # noqa: E402
from pymavlink import mavutil  # noqa: E402

from gcs.daemon import DaemonSettings, GcsDaemon  # noqa: E402
from gcs.link import Dispatcher, MavLink, Router  # noqa: E402
from gcs.link.messages import leg_budgets_ack_msg  # noqa: E402
from gcs.services.planjob import warm_up  # noqa: E402
from gcs.services.situation import PlanSettings  # noqa: E402
from gcs.services.store import MissionStore  # noqa: E402
from missions.items import Flavour, ItemRow  # noqa: E402
from missions.mavlink.dialect import mavlink_for  # noqa: E402
from missions.mavlink.identity import (  # noqa: E402
    AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID, QGC_COMPONENT_ID,
)
from missions.mavlink.mission_server import MissionServer, ServerConfig  # noqa: E402
from missions.mavlink.replan import ReplanRequest  # noqa: E402
from missions.mavlink.replan_codec import request_msg  # noqa: E402
from missions.scenario import Scenario  # noqa: E402

MAV_AUTOPILOT_PX4, MAV_AUTOPILOT_ARDUPILOTMEGA, MAV_AUTOPILOT_INVALID = 12, 3, 8
MAV_TYPE_GCS, MAV_TYPE_QUADROTOR, MAV_TYPE_ONBOARD_CONTROLLER = 6, 2, 18


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class _Endpoint(threading.Thread):
    """A pymavlink udpout endpoint polled in a thread; subclasses handle messages."""

    heartbeat_period_s = 0.2

    def __init__(self, gcs_port: int, *, system_id: int, component_id: int) -> None:
        super().__init__(daemon=True)
        self.conn: Any = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{gcs_port}", source_system=system_id,
            source_component=component_id)
        self.mav = mavlink_for(self.conn, source_system=system_id, source_component=component_id)
        self.system_id = system_id
        self._stop_event = threading.Event()
        self._lock = threading.Lock()
        self.silent = False  # stop heartbeats (a lost link)

    def heartbeat(self) -> Any:
        raise NotImplementedError

    def on_message(self, msg: Any, now_s: float) -> list[Any]:
        return []

    def on_tick(self, now_s: float) -> list[Any]:
        return []

    def send(self, msg: Any) -> None:
        with self._lock:
            self.mav.send(msg)

    def run(self) -> None:
        next_hb = 0.0
        while not self._stop_event.is_set():
            now = time.monotonic()
            if now >= next_hb and not self.silent:
                self.send(self.heartbeat())
                next_hb = now + self.heartbeat_period_s
            got = False
            while (msg := self.conn.recv_msg()) is not None:
                got = True
                if msg.get_type() != "BAD_DATA":
                    for out in self.on_message(msg, time.monotonic()):
                        self.send(out)
            for out in self.on_tick(time.monotonic()):
                self.send(out)
            if not got:
                time.sleep(0.002)

    def stop(self) -> None:
        self._stop_event.set()
        self.join(timeout=2)
        self.conn.close()


class FakeVehicle(_Endpoint):
    def __init__(self, gcs_port: int, *, system_id: int = 1,
                 flavour: Flavour = Flavour.PX4) -> None:
        super().__init__(gcs_port, system_id=system_id, component_id=1)
        self.flavour = flavour
        self.server = MissionServer(ServerConfig.for_flavour(flavour, system_id=system_id,
                                                             component_id=1))
        self.uploads = 0

    def heartbeat(self) -> Any:
        autopilot = (MAV_AUTOPILOT_ARDUPILOTMEGA if self.flavour is Flavour.ARDUPILOT
                     else MAV_AUTOPILOT_PX4)
        return self.mav.heartbeat_encode(MAV_TYPE_QUADROTOR, autopilot, 128 | 1, 0x03040000, 4)

    def on_message(self, msg: Any, now_s: float) -> list[Any]:
        before = self.server.stored()
        out = self.server.on_message(msg, now_s)
        if self.server.stored() is not before:
            self.uploads += 1
        return out

    def on_tick(self, now_s: float) -> list[Any]:
        return self.server.on_tick(now_s)

    def stored(self) -> tuple[ItemRow, ...]:
        return self.server.stored()


@dataclass(frozen=True, slots=True, kw_only=True)
class Heard:
    msg: Any
    at_s: float  # time.monotonic() when it arrived


class FakeAgent(_Endpoint):
    """Sends REPLAN_REQUEST, records REPLAN_STATUS and LEG_BUDGETS (and acknowledges them)."""

    def __init__(self, gcs_port: int, *, system_id: int = 1, ack_budgets: bool = True) -> None:
        super().__init__(gcs_port, system_id=system_id, component_id=AGENT_COMPONENT_ID)
        self.statuses: list[Heard] = []
        self.budgets: list[Any] = []
        self.ack_budgets = ack_budgets

    def heartbeat(self) -> Any:
        return self.mav.heartbeat_encode(MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID, 0, 0, 4)

    def on_message(self, msg: Any, now_s: float) -> list[Any]:
        if getattr(msg, "target_system", None) != self.system_id:
            return []
        kind = msg.get_type()
        if kind == "REPLAN_STATUS":
            self.statuses.append(Heard(msg=msg, at_s=now_s))
        elif kind == "LEG_BUDGETS" and msg.target_component == AGENT_COMPONENT_ID:
            self.budgets.append(msg)
            if self.ack_budgets:
                got = sorted({(m.leg_index_start, m.count) for m in self.budgets
                              if m.mission_crc32 == msg.mission_crc32})
                nxt = 0
                for start, n in got:
                    if start <= nxt:
                        nxt = max(nxt, start + n)
                return [leg_budgets_ack_msg(target_system=msg.get_srcSystem(),
                                            target_component=msg.get_srcComponent(),
                                            crc32=msg.mission_crc32,
                                            total_legs=msg.total_legs, next_leg_index=nxt)]
        return []

    def request(self, req: ReplanRequest) -> float:
        """Send a request; returns when (time.monotonic()) it left."""
        self.send(request_msg(req, target_system=GCS_SYSTEM_ID, target_component=GCS_COMPONENT_ID))
        return time.monotonic()

    def statuses_for(self, request_id: int) -> list[Heard]:
        return [h for h in list(self.statuses) if h.msg.request_id == request_id]

    def final_for(self, request_id: int, *, since_s: float = -math.inf) -> Heard | None:
        """The first final status for ``request_id`` heard at or after ``since_s``
        (``time.monotonic()``): a fuzzer may have used the same id before."""
        for h in self.statuses_for(request_id):
            if h.msg.state in (2, 3, 4) and h.at_s >= since_s:
                return h
        return None


class FakeGroundStation(_Endpoint):
    """An operator's ground station on the GCS port, as QGroundControl runs (255/190): it only
    listens, and records every STATUSTEXT."""

    def __init__(self, gcs_port: int) -> None:
        super().__init__(gcs_port, system_id=GCS_SYSTEM_ID, component_id=QGC_COMPONENT_ID)
        self.texts: list[Any] = []

    def heartbeat(self) -> Any:
        return self.mav.heartbeat_encode(MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0, 0, 4)

    def on_message(self, msg: Any, now_s: float) -> list[Any]:
        if msg.get_type() == "STATUSTEXT":
            self.texts.append(msg)
        return []


async def wait_until(predicate: Any, *, timeout_s: float, poll_s: float = 0.02) -> bool:
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout_s
    while loop.time() < end:
        if predicate():
            return True
        await asyncio.sleep(poll_s)
    return bool(predicate())


@contextlib.contextmanager
def endpoints(*items: _Endpoint) -> Iterator[None]:
    for e in items:
        e.start()
    try:
        yield
    finally:
        for e in items:
            e.stop()


def make_daemon(scenario: Scenario, *, port: int, executor: Executor, store: MissionStore,
                plan_settings: PlanSettings | None = None,
                settings: DaemonSettings | None = None) -> GcsDaemon:
    dispatcher = Dispatcher()
    link = MavLink(f"udpin:127.0.0.1:{port}", dispatcher=dispatcher, source_system=GCS_SYSTEM_ID,
                   source_component=GCS_COMPONENT_ID)
    router = Router([link], dispatcher)
    return GcsDaemon(router=router, scenario=scenario,
                     plan_settings=plan_settings or PlanSettings(),
                     executor=executor, store=store,
                     settings=settings or DaemonSettings(heartbeat_period_s=0.2))


@contextlib.asynccontextmanager
async def serving(daemon: GcsDaemon) -> AsyncIterator[GcsDaemon]:
    task = asyncio.create_task(daemon.run())
    await daemon.started.wait()
    try:
        yield daemon
    finally:
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task
        daemon.router.close()


@pytest.fixture(scope="session")
def process_pool() -> Iterator[ProcessPoolExecutor]:
    """Two spawned planner workers, warmed once for the whole session."""
    pool = ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn"))
    for f in [pool.submit(warm_up) for _ in range(2)]:
        f.result(timeout=60)
    yield pool
    pool.shutdown(cancel_futures=True)
