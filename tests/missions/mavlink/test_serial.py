"""Serial links (``DEVICE,BAUD``): the URL check, and MavConnection over two linked ptys against a
plain pymavlink serial connection (what a companion computer has to its autopilot)."""

from __future__ import annotations

import asyncio
import os
import pty
import select
import threading
import time
import tty
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from pymavlink import mavutil

from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.connection import (
    SERIAL_DEFAULT_BAUD,
    MavConnection,
    SerialPort,
    check_url,
    serial_port,
    split_urls,
)
from missions.mavlink.dialect import mavlink_for

pytestmark = pytest.mark.timeout(30)

AGENT = (1, 191)
AUTOPILOT = (1, 1)


@pytest.mark.parametrize(("url", "port"), [
    ("/dev/ttyACM0,921600", SerialPort("/dev/ttyACM0", 921600)),
    ("/dev/ttyUSB0", SerialPort("/dev/ttyUSB0", SERIAL_DEFAULT_BAUD)),
    ("/dev/serial/by-path/pci-0000:00:14.0-usb-0:1:1.0,57600",
     SerialPort("/dev/serial/by-path/pci-0000:00:14.0-usb-0:1:1.0", 57600)),
])
def test_serial_urls_name_the_device_and_baud(url: str, port: SerialPort) -> None:
    assert check_url(url) == url
    assert serial_port(url) == port


def test_network_urls_are_not_serial() -> None:
    assert serial_port("udpin:0.0.0.0:14540") is None


@pytest.mark.parametrize(("url", "named"), [
    ("/dev/ttyACM0,abc", "'abc'"), ("/dev/ttyACM0,", "''"), ("/dev/ttyACM0,0", "'0'"),
    ("/dev/ttyACM0,57600,8N1", "'57600,8N1'"), ("/dev/ttyUSB0:57600", "/dev/ttyUSB0,57600"),
    ("ttyUSB0,57600", "DEVICE[,BAUD]"), ("/,57600", "device"),
])
def test_malformed_serial_urls_raise_naming_the_value(url: str, named: str) -> None:
    with pytest.raises(ValueError, match="connect URL") as info:
        check_url(url)
    assert repr(url) in str(info.value) and named in str(info.value)


def test_a_url_list_keeps_each_serial_baud_with_its_device() -> None:
    """UAV_GCS_CONNECT is comma-separated, and so is DEVICE,BAUD."""
    assert split_urls("udpin:0.0.0.0:14550, /dev/ttyACM0,921600,/dev/ttyUSB1,tcp:h:5760") == (
        "udpin:0.0.0.0:14550", "/dev/ttyACM0,921600", "/dev/ttyUSB1", "tcp:h:5760")


class LinkedPtys:
    """Two pseudo-terminals whose master ends a thread joins, like a null-modem cable: what is
    written to one slave device is read from the other."""

    def __init__(self) -> None:
        self.masters: list[int] = []
        self.slaves: list[int] = []
        for _ in range(2):
            master, slave = pty.openpty()
            tty.setraw(slave)  # no echo, no newline translation before pyserial opens it
            self.masters.append(master)
            self.slaves.append(slave)
        self.paths = [os.ttyname(s) for s in self.slaves]
        self._stop_r, self._stop_w = os.pipe()
        self._thread = threading.Thread(target=self._bridge, daemon=True)
        self._thread.start()

    def _bridge(self) -> None:
        other = {self.masters[0]: self.masters[1], self.masters[1]: self.masters[0]}
        while True:
            ready, _, _ = select.select([*self.masters, self._stop_r], [], [])
            if self._stop_r in ready:
                return
            for fd in ready:
                try:
                    data = os.read(fd, 4096)
                except OSError:
                    continue
                os.write(other[fd], data)

    def stop_bridge(self) -> None:
        if self._thread.is_alive():
            os.write(self._stop_w, b"x")
            self._thread.join(timeout=5)

    def close(self) -> None:
        self.stop_bridge()
        for fd in (*self.masters, *self.slaves, self._stop_r, self._stop_w):
            try:
                os.close(fd)
            except OSError:
                pass


@pytest.fixture
def ptys() -> Iterator[LinkedPtys]:
    linked = LinkedPtys()
    yield linked
    linked.close()


def _autopilot(path: str) -> Any:
    """A plain pymavlink serial connection on our dialect (the autopilot's end of the cable)."""
    conn = mavutil.mavlink_connection(path, baud=115200, source_system=AUTOPILOT[0],
                                      source_component=AUTOPILOT[1])
    assert isinstance(conn, mavutil.mavserial)
    mavlink_for(conn, source_system=AUTOPILOT[0], source_component=AUTOPILOT[1])
    return conn


def _status(request_id: int) -> Any:
    return mavlink.MAVLink_replan_status_message(255, 190, request_id, 1, 0, 0, 0.0, 0)


async def _until(predicate: Callable[[], bool], timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not predicate() and time.monotonic() < deadline:
        await asyncio.sleep(0.01)
    return predicate()


def test_messages_cross_a_serial_link_both_ways(ptys: LinkedPtys) -> None:
    """HEARTBEAT and REPLAN_STATUS from the autopilot reach the sink through ``run``; the same
    two from the MavConnection reach the autopilot's pymavlink."""
    got: list[Any] = []
    at_autopilot: list[Any] = []

    async def scenario() -> None:
        link = MavConnection(f"{ptys.paths[0]},115200", on_message=got.append,
                             source_system=AGENT[0], source_component=AGENT[1])
        autopilot = _autopilot(ptys.paths[1])
        task = asyncio.create_task(link.run())
        try:
            assert isinstance(link.conn, mavutil.mavserial) and link.conn.baud == 115200
            autopilot.mav.heartbeat_send(2, 12, 0, 0, 4)
            autopilot.mav.send(_status(41))
            assert await _until(lambda: len(got) >= 2)
            link.send(link.mav.heartbeat_encode(18, 8, 0, 0, 4))
            link.send(_status(42))

            def autopilot_has_both() -> bool:
                while (msg := autopilot.recv_msg()) is not None:
                    at_autopilot.append(msg)
                return len(at_autopilot) >= 2

            assert await _until(autopilot_has_both)
        finally:
            task.cancel()
            with pytest.raises(asyncio.CancelledError):
                await task
            autopilot.close()
            link.close()

    asyncio.run(scenario())
    assert [(m.get_type(), m.get_srcSystem(), m.get_srcComponent()) for m in got] == [
        ("HEARTBEAT", *AUTOPILOT), ("REPLAN_STATUS", *AUTOPILOT)]
    assert got[1].request_id == 41
    assert [(m.get_type(), m.get_srcComponent()) for m in at_autopilot] == [
        ("HEARTBEAT", AGENT[1]), ("REPLAN_STATUS", AGENT[1])]
    assert at_autopilot[1].request_id == 42


def test_frames_split_across_reads_and_garbage_between_frames_all_arrive(
        ptys: LinkedPtys) -> None:
    """A stream keeps a frame cut between reads, and junk between frames hides none of them."""
    got: list[Any] = []
    link = MavConnection(ptys.paths[0], on_message=got.append, source_system=AGENT[0],
                         source_component=AGENT[1])
    sender = mavlink.MAVLink(None, srcSystem=AUTOPILOT[0], srcComponent=AUTOPILOT[1])
    frames = [bytes(_status(k).pack(sender)) for k in range(10)]
    junk = b"\xfd\xff\x00\x00" + bytes(range(256)) * 2
    wire = b"".join(junk + f for f in frames)
    try:
        for start in range(0, len(wire), 97):  # cuts through frames and junk alike
            os.write(ptys.slaves[1], wire[start:start + 97])
            time.sleep(0.002)
            link.drain()
        deadline = time.monotonic() + 5
        while len(got) < 10 and time.monotonic() < deadline:
            link.drain()
            time.sleep(0.01)
    finally:
        link.close()
    assert [m.request_id for m in got if m.get_type() == "REPLAN_STATUS"] == list(range(10))


def test_an_idle_serial_link_waits_on_its_descriptor(ptys: LinkedPtys) -> None:
    """The read loop sleeps on the device's readiness: no drains while nothing arrives."""
    calls: list[float] = []

    async def scenario() -> None:
        link = MavConnection(f"{ptys.paths[0]},57600", on_message=lambda _: None,
                             source_system=AGENT[0], source_component=AGENT[1])
        drain = link.drain

        def counted() -> int:
            calls.append(time.monotonic())
            return drain()

        link.drain = counted  # type: ignore[method-assign]
        task = asyncio.create_task(link.run())
        try:
            await asyncio.sleep(0.3)
        finally:
            task.cancel()
            with pytest.raises(asyncio.CancelledError):
                await task
            link.close()

    asyncio.run(scenario())
    assert len(calls) <= 2  # a polling loop would have drained some 60 times


def test_a_vanished_device_is_not_spun_on(ptys: LinkedPtys) -> None:
    """The far end goes away (reads fail): the loop stops reading and retries the open about
    once a second instead of waking on an always-ready, always-failing descriptor."""
    reads: list[float] = []

    async def scenario() -> None:
        link = MavConnection(ptys.paths[0], on_message=lambda _: None,
                             source_system=AGENT[0], source_component=AGENT[1])
        recv = link.conn.recv

        def counted(n: int | None = None) -> Any:
            reads.append(time.monotonic())
            return recv(n)

        link.conn.recv = counted
        task = asyncio.create_task(link.run())
        try:
            await asyncio.sleep(0.1)
            ptys.stop_bridge()
            os.close(ptys.masters[0])  # the cable is pulled: the slave reads fail from now on
            ptys.masters[0] = -1
            await asyncio.sleep(0.6)
            assert not task.done()
        finally:
            task.cancel()
            with pytest.raises(asyncio.CancelledError):
                await task
            link.close()

    asyncio.run(scenario())
    assert len(reads) <= 5
