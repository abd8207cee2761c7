"""A simulator running in a background thread (its own event loop), and pymavlink clients.

In process so a test can look at the vehicle behind the wire; the traffic is still real UDP on
127.0.0.1. Ports are picked free.
"""

from __future__ import annotations

import asyncio
import os
import socket
import threading
import time
from collections.abc import Callable
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil  # noqa: E402

from missions.mavlink.dialect import mavlink_for  # noqa: E402
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID  # noqa: E402
from mavlink_sim.config import SimConfig  # noqa: E402
from mavlink_sim.endpoint.vehicle_endpoint import VehicleEndpoint  # noqa: E402
from mavlink_sim.server import build, serve  # noqa: E402
from mavlink_sim.vehicle.records import Outcome  # noqa: E402


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class SimThread:
    def __init__(self, config: SimConfig) -> None:
        self.config = config
        self.endpoints: list[VehicleEndpoint] = []
        self.outcomes: list[Outcome] = []
        self.error: BaseException | None = None
        self._ready = threading.Event()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._thread = threading.Thread(target=self._main, daemon=True)

    def __enter__(self) -> SimThread:
        self._thread.start()
        if not self._ready.wait(20):
            raise RuntimeError("simulator did not start")
        if self.error is not None:
            raise self.error
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    @property
    def vehicle_endpoint(self) -> VehicleEndpoint:
        return self.endpoints[0]

    def call(self, fn: Callable[[], Any]) -> Any:
        """Run ``fn`` on the simulator's loop (the vehicle is not thread safe) and return it."""
        assert self._loop is not None
        done = threading.Event()
        box: list[Any] = []

        def run() -> None:
            box.append(fn())
            done.set()
        self._loop.call_soon_threadsafe(run)
        assert done.wait(5)
        return box[0]

    def stop(self) -> list[Outcome]:
        if self._loop is not None and self._stop is not None and self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._stop.set)
            self._thread.join(10)
        return self.outcomes

    def _main(self) -> None:
        async def run() -> None:
            self._loop = asyncio.get_running_loop()
            self._stop = asyncio.Event()
            try:
                self.endpoints = await build(self.config)
            except BaseException as exc:
                self.error = exc
                self._ready.set()
                raise
            self._ready.set()
            self.outcomes = await serve(self.config, stop=self._stop, endpoints=self.endpoints)
        try:
            asyncio.run(run())
        except BaseException as exc:  # surfaced to the test through .error
            self.error = self.error or exc


def gcs_client(port: int, *, system: int = GCS_SYSTEM_ID, component: int = GCS_COMPONENT_ID) -> Any:
    """A pymavlink GCS listening where the vehicle sends (udpin), with our dialect bound."""
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=system,
                                      source_component=component)
    mavlink_for(conn, source_system=system, source_component=component)
    return conn


def wait_for(conn: Any, kind: str | list[str], *, timeout_s: float = 5.0,
             condition: Callable[[Any], bool] | None = None) -> Any:
    """The next message of ``kind`` that meets ``condition``, or None on timeout."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = conn.recv_match(type=kind, blocking=True, timeout=0.1)
        if msg is not None and (condition is None or condition(msg)):
            return msg
    return None


def say_hello(conn: Any) -> None:
    """Wait for the vehicle, then send a heartbeat so it learns our route."""
    assert wait_for(conn, "HEARTBEAT") is not None
    conn.mav.heartbeat_send(6, 8, 0, 0, 0)
