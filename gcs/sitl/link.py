"""The flight's own MAVLink client on ArduCopter SITL's spare port: it watches what the
autopilot reports and injects the scenario's fault through the autopilot's parameters."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gcs.demo_run import DemoError
from gcs.services.store import MissionStore
from gcs.sitl.autopilot import Sitl
from missions.scenario import Scenario

COPTER_AUTO, COPTER_BRAKE = 3, 17
FAULT_CELL_V = 3.70  # the resting voltage per cell the injected fault leaves the pack at
MAV_SEVERITY = ("EMERGENCY", "ALERT", "CRITICAL", "ERROR", "WARNING", "NOTICE", "INFO", "DEBUG")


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


def watch(sitl: Sitl, scenario: Scenario, state: Path, *, wall_limit_s: float) -> Watch:
    """Until the vehicle disarms after a flight (DemoError after ``wall_limit_s``)."""
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(sitl.spare_url, source_system=255, source_component=158)
    try:
        if conn.wait_heartbeat(timeout=30) is None:
            raise DemoError(f"no heartbeat on {sitl.spare_url}")
        conn.mav.request_data_stream_send(1, 1, mavutil.mavlink.MAV_DATA_STREAM_ALL, 4, 1)
        seen, store, was_held = Watch(), MissionStore(state), False
        fault = scenario.fault
        deadline = time.monotonic() + wall_limit_s
        while time.monotonic() < deadline and not seen.disarmed:
            msg = conn.recv_match(blocking=True, timeout=1.0)
            if msg is None:
                continue
            was_held = _observe(seen, msg, store, was_held)
            if (fault is not None and seen.fault_injected_at is None
                    and seen.boot_ms_at_arm is not None and seen.flight_s >= fault.onset_s):
                volts = FAULT_CELL_V * scenario.vehicle.battery.series_cells
                conn.mav.param_set_send(1, 1, b"SIM_BATT_VOLTAGE", volts,
                                        mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
                seen.fault_injected_at = time.time()
        if not seen.disarmed:
            raise DemoError(f"the vehicle was still flying after {wall_limit_s:.0f} s wall")
        return seen
    finally:
        conn.close()


def _observe(watch: Watch, msg: Any, store: MissionStore, was_held: bool) -> bool:
    kind = msg.get_type()
    if hasattr(msg, "time_boot_ms") and msg.get_srcComponent() == 1:
        watch.last_boot_ms = max(watch.last_boot_ms, int(msg.time_boot_ms))
    if kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
        armed = bool(msg.base_mode & 128)
        if armed and watch.armed_at is None:
            watch.armed_at, watch.boot_ms_at_arm = time.time(), watch.last_boot_ms
        if not armed and watch.armed_at is not None and watch.flight_s > 5.0:
            watch.disarmed = True
        if msg.custom_mode == COPTER_AUTO and was_held:
            watch.resumed_at.append(time.time())
        return msg.custom_mode == COPTER_BRAKE or (was_held and msg.custom_mode != COPTER_AUTO)
    if kind == "MISSION_ITEM_REACHED":
        record = store.get(1)
        if record is not None and 0 <= msg.seq < record.item_count:
            waypoint = record.waypoint_of_row[msg.seq]
            if waypoint is not None and waypoint not in watch.reached:
                watch.reached.append(waypoint)
    elif kind == "GLOBAL_POSITION_INT":
        watch.position_lla = (msg.lat * 1e-7, msg.lon * 1e-7, msg.alt * 1e-3)
    elif kind == "STATUSTEXT":
        watch.texts.append(f"{MAV_SEVERITY[min(msg.severity, 7)]} {msg.text}")
    return was_held
