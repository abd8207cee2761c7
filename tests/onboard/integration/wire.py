"""Test plumbing for the agent: frames packed and decoded for real, a small UDP fake vehicle,
the simulator as a subprocess, and a pymavlink GCS."""

from __future__ import annotations

import asyncio
import os
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil  # noqa: E402

from missions.items import ItemRow  # noqa: E402
from missions.mavlink import uav_replan_dialect as d  # noqa: E402
from missions.mavlink.dialect import mavlink_for  # noqa: E402
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID  # noqa: E402
from missions.mavlink.mission_server import MissionServer, ServerConfig  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]
DATA = Path(__file__).resolve().parent / "data"


class _Sink:
    def __init__(self) -> None:
        self.buf = b""

    def write(self, buf: bytes) -> None:
        self.buf = bytes(buf)


def wire(build: Callable[[Any], Any], *, system: int = 1, component: int = 1) -> Any:
    """``build(mav)`` returns a message; it comes back packed by (system, component) and decoded."""
    sink = _Sink()
    mav = d.MAVLink(sink, srcSystem=system, srcComponent=component)
    mav.send(build(mav))
    return d.MAVLink(_Sink()).decode(bytearray(sink.buf))


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


PX4_MISSION_MODE = (4 << 16) | (4 << 24)


class FakeVehicle:
    """A PX4-like autopilot (sysid 1 compid 1) sending to the agent's udpin port.

    ``tick(now_s)`` sends one round of telemetry at vehicle time ``now_s``; commands are
    answered with ``ack_result`` (None: never answered; with ``acks_lost`` a mode command is
    carried out and its ACK lost on the way); MISSION_SET_CURRENT is echoed in
    MISSION_CURRENT; the mission protocol is the real vehicle-side state machine.
    """

    def __init__(self, agent_port: int, *, rows: tuple[ItemRow, ...] = ()) -> None:
        self.conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{agent_port}",
                                               source_system=1, source_component=1)
        self.mav = mavlink_for(self.conn, source_system=1, source_component=1)
        self.server = MissionServer(ServerConfig())
        self.server.load(0, rows)
        self.custom_mode = PX4_MISSION_MODE
        self.seq = 0
        self.cells_v = [3.9, 3.9, 3.9, 3.9]
        self.current_a = 15.0
        self.ack_result: int | None = 0
        self.acks_lost = False
        self.received: list[Any] = []

    def close(self) -> None:
        self.conn.close()

    def tick(self, now_s: float) -> None:
        ms = int(now_s * 1000)
        m = self.mav
        m.send(m.heartbeat_encode(2, 12, 1 | 128, self.custom_mode, 4))
        m.send(m.system_time_encode(0, ms))
        m.send(m.home_position_encode(473977420, 85455940, 488000, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0))
        m.send(m.global_position_int_encode(ms, 473977420, 85455940, 518000, 30000, 600, 0, 0, 0))
        m.send(m.vfr_hud_encode(6.0, 6.0, 0, 50, 518.0, 0.0))
        m.send(m.mission_current_encode(self.seq, len(self.server.stored(0)), 2, 1))
        volts = [round(v * 1000) for v in self.cells_v] + [65535] * 6
        m.send(m.battery_status_encode(0, 0, 0, 2500, volts, round(self.current_a * 100),
                                       int(now_s * self.current_a / 3.6), -1, 90, 0, 0,
                                       [0, 0, 0, 0]))

    def serve(self, now_wall_s: float) -> None:
        """Answer whatever the agent sent since the last call."""
        while (msg := self.conn.recv_msg()) is not None:
            if msg.get_type() == "BAD_DATA":
                continue
            self.received.append(msg)
            for out in self.server.on_message(msg, now_wall_s):
                self.mav.send(out)
            kind = msg.get_type()
            if kind == "COMMAND_LONG" and self.acks_lost:
                if int(msg.command) == 176:
                    self.custom_mode = (int(msg.param2) << 16) | (int(msg.param3) << 24)
            elif kind == "COMMAND_LONG" and self.ack_result is not None:
                if int(msg.command) == 176 and self.ack_result == 0:
                    self.custom_mode = (int(msg.param2) << 16) | (int(msg.param3) << 24)
                self.mav.send(self.mav.command_ack_encode(int(msg.command), self.ack_result, 0,
                                                          0, msg.get_srcSystem(),
                                                          msg.get_srcComponent()))
            elif kind == "MISSION_SET_CURRENT":
                self.seq = int(msg.seq)
                self.mav.send(self.mav.mission_current_encode(self.seq,
                                                              len(self.server.stored(0)), 2, 1))
        for out in self.server.on_tick(now_wall_s):
            self.mav.send(out)

    def of_type(self, kind: str) -> list[Any]:
        return [m for m in self.received if m.get_type() == kind]

    async def run(self, *, rate_hz: float = 20.0, vehicle_speedup: float = 1.0,
                  start_s: float = 100.0) -> None:
        """Telemetry at ``rate_hz`` (wall) and answers, until cancelled."""
        loop = asyncio.get_running_loop()
        t0 = loop.time()
        next_tick = t0
        while True:
            now = loop.time()
            self.serve(now)
            if now >= next_tick:
                self.tick(start_s + (now - t0) * vehicle_speedup)
                next_tick += 1.0 / rate_hz
            await asyncio.sleep(0.005)


def gcs_client(port: int, *, system: int = GCS_SYSTEM_ID, component: int = GCS_COMPONENT_ID) -> Any:
    """A pymavlink GCS listening where the simulator sends (udpin), with our dialect bound."""
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=system,
                                      source_component=component)
    mavlink_for(conn, source_system=system, source_component=component)
    return conn


def simulator(*, scenario: str, start_at_s: float, speedup: float, gcs_port: int,
              companion_port: int) -> subprocess.Popen[str]:
    """``mavlink-sim run`` flying the scenario from ``start_at_s`` (autostarted)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(
        [sys.executable, "-m", "mavlink_sim", "run", "--scenario", scenario, "--autostart",
         "--start-at", str(start_at_s), "--speedup", str(speedup), "--gcs-port", str(gcs_port),
         "--companion-port", str(companion_port)],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def stop(proc: subprocess.Popen[str]) -> str:
    proc.terminate()
    try:
        _, err = proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
    return err


def wall() -> float:
    return time.monotonic()
