"""MAVSDK (a third-party client) uploads to and downloads from our MissionServer over UDP.

The vehicle endpoint here is a minimal test harness (heartbeat + the server machine on a
pymavlink socket in a thread), not the simulator; it uses wall time as a link would.
"""

from __future__ import annotations

import asyncio
import math
import os
import socket
import threading
import time
from collections.abc import Iterator

os.environ["MAVLINK20"] = "1"

import pytest
from pymavlink import mavutil

from missions.items import Flavour, ItemRow, same_mission
from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.dialect import mavlink_for
from missions.mavlink.mission_server import MissionServer
from tests.missions.mavlink.conftest import make_rows

mavsdk = pytest.importorskip("mavsdk.asyncio")
mission_raw = pytest.importorskip("mavsdk.asyncio.plugins.mission_raw")

pytestmark = pytest.mark.integration


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Vehicle(threading.Thread):
    def __init__(self, port: int, server: MissionServer) -> None:
        super().__init__(daemon=True)
        self.server = server
        self.conn = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{port}", source_system=1, source_component=1
        )
        self.mav = mavlink_for(self.conn, source_system=1, source_component=1)
        self.stop = threading.Event()

    def run(self) -> None:
        next_beat = 0.0
        while not self.stop.is_set():
            now = time.monotonic()
            out = self.server.on_tick(now)
            msg = self.conn.recv_match(blocking=True, timeout=0.01)
            if msg is not None and msg.get_type() != "BAD_DATA":
                out += self.server.on_message(msg, now)
            if now >= next_beat:
                self.mav.heartbeat_send(
                    mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4,
                    mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 0, mavlink.MAV_STATE_STANDBY,
                )
                next_beat = now + 0.5
            for m in out:
                self.mav.send(m)
        self.conn.close()


@pytest.fixture
def vehicle() -> Iterator[tuple[Vehicle, int]]:
    port = _free_udp_port()
    v = Vehicle(port, MissionServer())
    v.start()
    try:
        yield v, port
    finally:
        v.stop.set()
        v.join(timeout=2)


def _to_mavsdk(row: ItemRow) -> object:
    return mission_raw.MissionItem(
        seq=row.seq, frame=row.frame, command=row.command, current=row.current,
        autocontinue=row.autocontinue, param1=row.param1, param2=row.param2,
        param3=row.param3, param4=row.param4, x=row.x, y=row.y, z=row.z,
        mission_type=row.mission_type,
    )


async def _upload_then_download(port: int, rows: list[ItemRow]) -> list[object]:
    config = mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.GROUND_STATION)
    async with mavsdk.Mavsdk(config) as sdk:
        await sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = await sdk.first_autopilot(timeout_s=5.0)
        assert system is not None
        plugin = mission_raw.MissionRawAsync(system)
        await plugin.upload_mission([_to_mavsdk(r) for r in rows])
        return list(await plugin.download_mission())


def test_mavsdk_upload_and_download_round_trip(vehicle: tuple[Vehicle, int]) -> None:
    """MAVSDK MissionRaw uploads rows our server keeps as PX4 does, and downloads them back."""
    v, port = vehicle
    rows = make_rows(5)
    got = asyncio.run(asyncio.wait_for(_upload_then_download(port, rows), timeout=20))
    stored = v.server.stored()
    assert len(stored) == len(rows)
    assert same_mission(stored, rows, Flavour.PX4)
    assert [g.seq for g in got] == [r.seq for r in rows]  # type: ignore[attr-defined]
    assert [g.x for g in got] == [r.x for r in rows]  # type: ignore[attr-defined]
    assert math.isnan(got[0].param4)  # type: ignore[attr-defined]
