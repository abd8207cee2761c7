"""The flight's own MAVLink client on the SITL's spare port: it sets parameters, watches what the
autopilot reports and injects the scenario's fault through the autopilot's parameters."""

from __future__ import annotations

import struct
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gcs.demo.processes import DemoError
from gcs.services.store import MissionStore
from gcs.sitl.autopilot import ParamSet, Sitl
from missions.commands import MavCmd
from missions.mavlink import uav_replan_dialect as dialect
from missions.scenario import Scenario

WATCH_SOURCE = (255, 158)  # sysid/compid of the watcher: not the GCS tools' 255/195


@dataclass(slots=True, kw_only=True)
class Watch:
    """What the autopilot reported during the flight (wall times from ``time.time()``)."""

    armed_at: float | None = None
    boot_ms_at_arm: int | None = None
    last_boot_ms: int = 0
    fault_injected_at: float | None = None
    resumed_at: list[float] = field(default_factory=list)
    reached: list[str] = field(default_factory=list)
    texts: list[str] = field(default_factory=list)
    position_lla: tuple[float, float, float] | None = None
    disarmed: bool = False

    @property
    def flight_s(self) -> float:
        if self.boot_ms_at_arm is None:
            return 0.0
        return (self.last_boot_ms - self.boot_ms_at_arm) / 1000.0


def param_wire_value(param: ParamSet) -> float:
    """PARAM_SET's float field: an int32 parameter travels as its bytes (MAVLink's byte-wise
    encoding, which PX4 uses)."""
    if param.integer:
        return float(struct.unpack("<f", struct.pack("<i", round(param.value)))[0])
    return float(param.value)


def set_params(url: str, params: tuple[ParamSet, ...], *, timeout_s: float = 30.0) -> None:
    """Set each parameter and wait for the autopilot to echo it (DemoError otherwise)."""
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(url, source_system=WATCH_SOURCE[0],
                                      source_component=WATCH_SOURCE[1])
    try:
        if conn.wait_heartbeat(timeout=timeout_s) is None:
            raise DemoError(f"no heartbeat on {url}")
        for param in params:
            _set_one(conn, param, timeout_s=timeout_s)
    finally:
        conn.close()


def _set_one(conn: Any, param: ParamSet, *, timeout_s: float) -> None:
    wire = param_wire_value(param)
    kind = _param_type(param)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        conn.mav.param_set_send(1, 1, param.name.encode(), wire, kind)
        echo = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=1.0)
        if echo is not None and echo.param_id == param.name and \
                abs(echo.param_value - wire) <= 1e-6 * max(abs(wire), 1.0):
            return
    raise DemoError(f"the autopilot did not take {param.name} = {param.value:g}")


def watch(sitl: Sitl, scenario: Scenario, state: Path, *, wall_limit_s: float) -> Watch:
    """Until the vehicle disarms after a flight (DemoError after ``wall_limit_s``)."""
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(sitl.spare_url, source_system=WATCH_SOURCE[0],
                                      source_component=WATCH_SOURCE[1])
    try:
        if conn.wait_heartbeat(timeout=30) is None:
            raise DemoError(f"no heartbeat on {sitl.spare_url}")
        # ArduPilot streams on request; PX4 takes a message interval (2 Hz of position).
        conn.mav.request_data_stream_send(1, 1, mavutil.mavlink.MAV_DATA_STREAM_ALL, 4, 1)
        conn.mav.command_long_send(1, 1, MavCmd.SET_MESSAGE_INTERVAL, 0,
                                   dialect.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 500_000, 0, 0, 0, 0,
                                   0)
        seen, store, was_held = Watch(), MissionStore(state), False
        fault = scenario.fault
        deadline = time.monotonic() + wall_limit_s
        while time.monotonic() < deadline and not seen.disarmed:
            msg = conn.recv_match(blocking=True, timeout=1.0)
            if msg is None:
                continue
            was_held = _observe(seen, msg, store, was_held, sitl)
            if (fault is not None and sitl.fault and seen.fault_injected_at is None
                    and seen.boot_ms_at_arm is not None and seen.flight_s >= fault.onset_s):
                for param in sitl.fault:
                    conn.mav.param_set_send(
                        1, 1, param.name.encode(), param_wire_value(param),
                        _param_type(param))
                seen.fault_injected_at = time.time()
        if not seen.disarmed:
            raise DemoError(f"the vehicle was still flying after {wall_limit_s:.0f} s wall")
        return seen
    finally:
        conn.close()


def _observe(watch: Watch, msg: Any, store: MissionStore, was_held: bool, sitl: Sitl) -> bool:
    kind = msg.get_type()
    if hasattr(msg, "time_boot_ms") and msg.get_srcComponent() == 1:
        watch.last_boot_ms = max(watch.last_boot_ms, int(msg.time_boot_ms))
    if kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
        armed = bool(msg.base_mode & 128)
        if armed and watch.armed_at is None:
            watch.armed_at, watch.boot_ms_at_arm = time.time(), watch.last_boot_ms
        if not armed and watch.armed_at is not None and watch.flight_s > 5.0:
            watch.disarmed = True
        flying_mission = msg.custom_mode in sitl.mission_modes
        if flying_mission and was_held:
            watch.resumed_at.append(time.time())
        return msg.custom_mode in sitl.hold_modes or (was_held and not flying_mission)
    if kind == "MISSION_ITEM_REACHED":
        record = store.get(1)
        if record is not None and 0 <= msg.seq < record.item_count:
            waypoint = record.waypoint_of_row[msg.seq]
            if waypoint is not None and waypoint not in watch.reached:
                watch.reached.append(waypoint)
    elif kind == "GLOBAL_POSITION_INT":
        watch.position_lla = (msg.lat * 1e-7, msg.lon * 1e-7, msg.alt * 1e-3)
    elif kind == "STATUSTEXT":
        watch.texts.append(f"{_severity_name(msg.severity)} {msg.text}")
        # The agent says so as it resumes: a hold shorter than the autopilot's heartbeat
        # period (a fast replan) shows in no HEARTBEAT, and the resume must still count.
        if str(msg.text).startswith("Resume:"):
            return True
    return was_held


def _param_type(param: ParamSet) -> int:
    return dialect.MAV_PARAM_TYPE_INT32 if param.integer else dialect.MAV_PARAM_TYPE_REAL32


def _severity_name(severity: int) -> str:
    """MAV_SEVERITY_WARNING -> WARNING; an unknown value by its number."""
    entry = dialect.enums["MAV_SEVERITY"].get(int(severity))
    return entry.name.removeprefix("MAV_SEVERITY_") if entry is not None else str(severity)
