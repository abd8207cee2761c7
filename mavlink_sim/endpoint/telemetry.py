"""Telemetry the vehicle streams, built from snapshots with our dialect's encoders.

Stream intervals are in vehicle time, so a sped-up flight gives a client the same samples per
flight second as a real-time one; HEARTBEAT alone is wall time (clients time out on it).
BATTERY_STATUS carries what a real autopilot knows: cell voltages, the measured current, the
measured charge drawn and a coulomb-count remaining percentage against the nominal capacity;
time_remaining is 0 (unknown). Truth (SOC, power) stays in the truth log.
"""

from __future__ import annotations

import math
from typing import Any

from missions.items import Flavour
from missions.mavlink import uav_replan_dialect as mavlink
from mavlink_sim.endpoint.modes import custom_mode
from mavlink_sim.vehicle.records import Event, FlightMode, Snapshot

Message = mavlink.MAVLink_message
UINT16_MAX = 65535

DEFAULT_RATES_HZ: dict[int, float] = {
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: 1.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 1.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 5.0,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 5.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 5.0,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 2.0,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
}
ON_REQUEST = frozenset({mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION})

_SENSORS = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
            | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
            | mavlink.MAV_SYS_STATUS_SENSOR_GPS | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
            | mavlink.MAV_SYS_STATUS_PREARM_CHECK)
CAPABILITIES = (mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
_LANDED_STATE = {FlightMode.TAKEOFF: mavlink.MAV_LANDED_STATE_TAKEOFF,
                 FlightMode.LAND: mavlink.MAV_LANDED_STATE_LANDING}


def _clamp_int(value: float, lo: int, hi: int) -> int:
    if not math.isfinite(value):
        return lo
    return int(max(lo, min(hi, round(value))))


class Telemetry:
    """What to send when; ``mav`` is the vehicle's MAVLink object (used only to encode)."""

    def __init__(self, mav: Any, *, flavour: Flavour, unix_start_us: int) -> None:
        self._mav = mav
        self.flavour = flavour
        self._unix_start_us = unix_start_us
        self.intervals_s: dict[int, float] = {k: 1.0 / hz for k, hz in DEFAULT_RATES_HZ.items()}
        self._next_s: dict[int, float] = {}

    def supports(self, msg_id: int) -> bool:
        return msg_id in DEFAULT_RATES_HZ or msg_id in ON_REQUEST

    def set_interval(self, msg_id: int, interval_us: float) -> bool:
        """SET_MESSAGE_INTERVAL: -1 stops a stream, 0 restores its default. False: unknown."""
        if msg_id not in DEFAULT_RATES_HZ or not math.isfinite(interval_us):
            return False
        if interval_us < 0:
            self.intervals_s[msg_id] = 0.0
        elif interval_us == 0:
            self.intervals_s[msg_id] = 1.0 / DEFAULT_RATES_HZ[msg_id]
        else:
            self.intervals_s[msg_id] = max(interval_us * 1e-6, 0.01)
        self._next_s.pop(msg_id, None)
        return True

    def due(self, s: Snapshot) -> list[Message]:
        out = []
        for msg_id, interval in self.intervals_s.items():
            if interval <= 0.0:
                continue
            at = self._next_s.get(msg_id, -math.inf)
            if s.time_s + 1e-9 >= at:
                # Catch up from the current time, never in a burst after a pause.
                self._next_s[msg_id] = max(at + interval, s.time_s + 0.5 * interval)
                msg = self.message(msg_id, s)
                if msg is not None:
                    out.append(msg)
        return out

    def message(self, msg_id: int, s: Snapshot) -> Message | None:
        builder = _BUILDERS.get(msg_id)
        return None if builder is None else builder(self, s)

    # --- the messages -----------------------------------------------------------------------
    def heartbeat(self, s: Snapshot) -> Message:
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
        base |= mavlink.MAV_MODE_FLAG_GUIDED_ENABLED | mavlink.MAV_MODE_FLAG_AUTO_ENABLED
        if s.armed:
            base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        if s.failed:
            state = mavlink.MAV_STATE_EMERGENCY
        elif s.armed:
            state = mavlink.MAV_STATE_ACTIVE
        else:
            state = mavlink.MAV_STATE_STANDBY
        autopilot = (mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA if self.flavour is Flavour.ARDUPILOT
                     else mavlink.MAV_AUTOPILOT_PX4)
        return self._mav.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, autopilot, base,
                                          custom_mode(s.mode, self.flavour), state)

    def _boot_ms(self, s: Snapshot) -> int:
        return int(s.time_s * 1000.0) & 0xFFFFFFFF

    def _sys_status(self, s: Snapshot) -> Message:
        return self._mav.sys_status_encode(
            _SENSORS, _SENSORS, _SENSORS, 200, _clamp_int(s.voltage_v * 1000, 0, UINT16_MAX - 1),
            _clamp_int(s.measured_current_a * 100, -1, 32767), s.coulomb_remaining_pct,
            0, 0, 0, 0, 0, 0)

    def _battery(self, s: Snapshot) -> Message:
        cells = [_clamp_int(v * 1000, 0, UINT16_MAX - 1) for v in s.cell_voltages_v]
        voltages = (cells[:10] + [UINT16_MAX] * 10)[:10]
        ext = (cells[10:14] + [0] * 4)[:4]
        return self._mav.battery_status_encode(
            0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LION,
            _clamp_int(s.temperature_c * 100, -32767, 32766), voltages,
            _clamp_int(s.measured_current_a * 100, -1, 32767),
            _clamp_int(s.measured_charge_ah * 1000, 0, 2**31 - 1), -1,
            s.coulomb_remaining_pct, 0, mavlink.MAV_BATTERY_CHARGE_STATE_OK, ext)

    def _global_position(self, s: Snapshot) -> Message:
        return self._mav.global_position_int_encode(
            self._boot_ms(s), _clamp_int(s.lat_deg * 1e7, -(2**31), 2**31 - 1),
            _clamp_int(s.lon_deg * 1e7, -(2**31), 2**31 - 1),
            _clamp_int(s.alt_amsl_m * 1000, -(2**31), 2**31 - 1),
            _clamp_int(s.alt_rel_m * 1000, -(2**31), 2**31 - 1),
            _clamp_int(s.v_north_m_s * 100, -32767, 32767),
            _clamp_int(s.v_east_m_s * 100, -32767, 32767),
            _clamp_int(-s.v_up_m_s * 100, -32767, 32767),
            _clamp_int(s.heading_deg * 100, 0, 35999))

    def _local_position(self, s: Snapshot) -> Message:
        return self._mav.local_position_ned_encode(
            self._boot_ms(s), s.local_north_m, s.local_east_m, -s.alt_rel_m,
            s.v_north_m_s, s.v_east_m_s, -s.v_up_m_s)

    def _attitude(self, s: Snapshot) -> Message:
        yaw = math.radians(s.heading_deg)
        if yaw > math.pi:
            yaw -= 2.0 * math.pi
        return self._mav.attitude_encode(self._boot_ms(s), s.roll_rad, s.pitch_rad, yaw,
                                         0.0, 0.0, 0.0)

    def _vfr_hud(self, s: Snapshot) -> Message:
        return self._mav.vfr_hud_encode(
            s.airspeed_m_s, math.hypot(s.v_east_m_s, s.v_north_m_s),
            _clamp_int(s.heading_deg, 0, 359), s.throttle_pct, s.alt_amsl_m, s.v_up_m_s)

    def _extended_sys_state(self, s: Snapshot) -> Message:
        if s.landed:
            landed = mavlink.MAV_LANDED_STATE_ON_GROUND
        else:
            landed = _LANDED_STATE.get(s.mode, mavlink.MAV_LANDED_STATE_IN_AIR)
        return self._mav.extended_sys_state_encode(mavlink.MAV_VTOL_STATE_UNDEFINED, landed)

    def _home(self, s: Snapshot) -> Message:
        return self._mav.home_position_encode(
            _clamp_int(s.home_lat_deg * 1e7, -(2**31), 2**31 - 1),
            _clamp_int(s.home_lon_deg * 1e7, -(2**31), 2**31 - 1),
            _clamp_int(s.home_alt_amsl_m * 1000, -(2**31), 2**31 - 1),
            0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0)

    def _system_time(self, s: Snapshot) -> Message:
        return self._mav.system_time_encode(self._unix_start_us + int(s.time_s * 1e6),
                                            self._boot_ms(s))

    def _gps(self, s: Snapshot) -> Message:
        course = _clamp_int(s.heading_deg * 100, 0, 35999)
        return self._mav.gps_raw_int_encode(
            int(s.time_s * 1e6), mavlink.GPS_FIX_TYPE_3D_FIX,
            _clamp_int(s.lat_deg * 1e7, -(2**31), 2**31 - 1),
            _clamp_int(s.lon_deg * 1e7, -(2**31), 2**31 - 1),
            _clamp_int(s.alt_amsl_m * 1000, -(2**31), 2**31 - 1), 80, 120,
            _clamp_int(math.hypot(s.v_east_m_s, s.v_north_m_s) * 100, 0, UINT16_MAX - 1),
            course, 14)

    def mission_current(self, s: Snapshot) -> Message:
        if s.mission_count == 0:
            return self._mav.mission_current_encode(0, UINT16_MAX,
                                                    mavlink.MISSION_STATE_NO_MISSION, 0)
        if s.mission_finished:
            state = mavlink.MISSION_STATE_COMPLETE
        elif s.mode is FlightMode.MISSION:
            state = mavlink.MISSION_STATE_ACTIVE
        else:
            state = (mavlink.MISSION_STATE_NOT_STARTED if s.landed
                     else mavlink.MISSION_STATE_PAUSED)
        in_mission = 1 if s.mode is FlightMode.MISSION else 0
        return self._mav.mission_current_encode(s.mission_seq, s.mission_count, state, in_mission)

    def autopilot_version(self, system_id: int) -> Message:
        return self._mav.autopilot_version_encode(
            CAPABILITIES, 0x01040000, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, system_id)

    def for_event(self, event: Event, s: Snapshot) -> list[Message]:
        out = [self._mav.statustext_encode(int(event.severity), event.text[:50].encode())]
        if event.kind == "reached" and event.seq >= 0:
            out.append(self._mav.mission_item_reached_encode(event.seq))
        if event.kind in ("current", "mission", "finished", "reached"):
            out.append(self.mission_current(s))
        return out


_BUILDERS = {
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: Telemetry._sys_status,
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: Telemetry._system_time,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: Telemetry._gps,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: Telemetry._attitude,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: Telemetry._local_position,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: Telemetry._global_position,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: Telemetry.mission_current,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: Telemetry._vfr_hud,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: Telemetry._battery,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: Telemetry._extended_sys_state,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: Telemetry._home,
}
