"""COMMAND_LONG / COMMAND_INT (and SET_MODE, MISSION_SET_CURRENT) applied to the vehicle.

Every command gets a COMMAND_ACK from this vehicle to its sender. Params are checked before any
``int()``: PX4-style clients fill unused params with NaN. Unknown commands are UNSUPPORTED;
known ones the vehicle cannot do now are DENIED.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from missions.commands import GLOBAL_FRAMES, MavCmd, MavFrame
from missions.geo import geodetic_to_enu
from missions.items import Flavour
from missions.mavlink import uav_replan_dialect as mavlink
from mavlink_sim.endpoint.modes import mode_from_command, mode_from_custom
from mavlink_sim.endpoint.telemetry import Message, Telemetry
from mavlink_sim.vehicle.model import CommandResult, SimVehicle
from mavlink_sim.vehicle.records import FlightMode

FORCE_DISARM_MAGIC = 21196
CMD_GET_HOME_POSITION = 410
CMD_REQUEST_AUTOPILOT_CAPABILITIES = 520
CMD_DO_SET_MISSION_CURRENT = 224
_AMSL_FRAMES = frozenset({MavFrame.GLOBAL, MavFrame.GLOBAL_INT})
_RESULT = {CommandResult.ACCEPTED: mavlink.MAV_RESULT_ACCEPTED,
           CommandResult.DENIED: mavlink.MAV_RESULT_DENIED,
           CommandResult.FAILED: mavlink.MAV_RESULT_FAILED}


def _finite(*values: float) -> bool:
    return all(isinstance(v, float | int) and math.isfinite(v) for v in values)


class Commands:
    def __init__(self, vehicle: SimVehicle, telemetry: Telemetry, mav: Any, *,
                 flavour: Flavour, system_id: int) -> None:
        self.vehicle = vehicle
        self.telemetry = telemetry
        self._mav = mav
        self.flavour = flavour
        self.system_id = system_id

    def on_message(self, msg: Any) -> list[Message]:
        kind = msg.get_type()
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            return self._command(msg, is_int=kind == "COMMAND_INT")
        if kind == "SET_MODE":
            mode = mode_from_custom(int(msg.custom_mode), self.flavour)
            if mode is not None:
                self.vehicle.set_mode(mode)
            return []
        if kind == "MISSION_SET_CURRENT":
            self.vehicle.set_current(int(msg.seq))
            return [self.telemetry.mission_current(self.vehicle.snapshot())]
        if kind == "PING" and int(msg.target_system) == 0:
            return [self._mav.ping_encode(int(msg.time_usec), int(msg.seq),
                                          msg.get_srcSystem(), msg.get_srcComponent())]
        return []

    # --- commands ---------------------------------------------------------------------------
    def _command(self, msg: Any, *, is_int: bool) -> list[Message]:
        command = int(msg.command)
        params = [float(getattr(msg, f"param{k}")) for k in range(1, 5)]
        if is_int:
            frame = int(msg.frame)
            scale = 1e-7 if frame in GLOBAL_FRAMES else 1.0
            params += [int(msg.x) * scale, int(msg.y) * scale, float(msg.z)]
        else:
            frame = MavFrame.GLOBAL
            params += [float(msg.param5), float(msg.param6), float(msg.param7)]
        handler = self._handlers.get(command)
        extra: list[Message] = []
        if handler is None:
            result = mavlink.MAV_RESULT_UNSUPPORTED
        else:
            result, extra = handler(self, params, frame)
        ack = self._mav.command_ack_encode(command, result, 0, 0, msg.get_srcSystem(),
                                           msg.get_srcComponent())
        return [ack, *extra]

    def _done(self, result: CommandResult) -> tuple[int, list[Message]]:
        return _RESULT[result], []

    def _arm(self, p: list[float], frame: int) -> tuple[int, list[Message]]:
        if not _finite(p[0]):
            return mavlink.MAV_RESULT_DENIED, []
        if p[0] >= 0.5:
            return self._done(self.vehicle.arm())
        force = _finite(p[1]) and int(p[1]) == FORCE_DISARM_MAGIC
        return self._done(self.vehicle.disarm(force=force))

    def _takeoff(self, p: list[float], frame: int) -> tuple[int, list[Message]]:
        alt = p[6]
        if not _finite(alt):
            return self._done(self.vehicle.takeoff(math.nan))
        if self.flavour is Flavour.PX4 and frame in _AMSL_FRAMES:
            # PX4 reads param7 above sea level; a client that sends a relative one still flies.
            above_home = alt - (self.vehicle.world.env.origin.alt_amsl_m
                                + self.vehicle.world.home_enu_m[2])
            if 0.5 <= above_home <= 500.0:
                alt = above_home
        return self._done(self.vehicle.takeoff(alt))

    def _set_mode(self, p: list[float], frame: int) -> tuple[int, list[Message]]:
        if not _finite(p[0], p[1], p[2] if self.flavour is Flavour.PX4 else 0.0):
            return mavlink.MAV_RESULT_DENIED, []
        mode = mode_from_command(p[1], p[2], self.flavour)
        if mode is None:
            return mavlink.MAV_RESULT_DENIED, []
        return self._done(self.vehicle.set_mode(mode))

    def _mission_start(self, p: list[float], frame: int) -> tuple[int, list[Message]]:
        first = int(p[0]) if _finite(p[0]) and p[0] >= 0 and p[0] < 65536 else None
        if first == 0 and self.vehicle.current_seq != 0:
            first = None  # 0 is also the "from the current item" default of many clients
        return self._done(self.vehicle.start_mission(first))

    def _rtl(self, p: list[float], frame: int) -> tuple[int, list[Message]]:
        return self._done(self.vehicle.set_mode(FlightMode.RTL))

    def _land(self, p: list[float], frame: int) -> tuple[int, list[Message]]:
        return self._done(self.vehicle.set_mode(FlightMode.LAND))

    def _reposition(self, p: list[float], frame: int) -> tuple[int, list[Message]]:
        lat, lon, alt = p[4], p[5], p[6]
        v = self.vehicle
        e, n, u = v.position_enu_m
        env = v.world.env
        if _finite(lat, lon) and (lat != 0 or lon != 0):
            if not (-90 < lat < 90 and -180 <= lon <= 180):
                return mavlink.MAV_RESULT_DENIED, []
            enu = geodetic_to_enu(env.origin, np.array([lat, lon, env.origin.alt_amsl_m]))
            e, n = float(enu[0]), float(enu[1])
        if _finite(alt):
            u = alt - env.origin.alt_amsl_m if frame in _AMSL_FRAMES else (
                v.world.home_enu_m[2] + alt)
            if not v.world.ground_up_m + 1.0 <= u <= v.world.ground_up_m + 500.0:
                return mavlink.MAV_RESULT_DENIED, []
        return self._done(v.reposition(e, n, u))

    def _message_interval(self, p: list[float], frame: int) -> tuple[int, list[Message]]:
        if not _finite(p[0], p[1]) or not 0 <= p[0] < 2**24:
            return mavlink.MAV_RESULT_DENIED, []
        ok = self.telemetry.set_interval(int(p[0]), p[1])
        return (mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_UNSUPPORTED), []

    def _request_message(self, p: list[float], frame: int) -> tuple[int, list[Message]]:
        if not _finite(p[0]) or not 0 <= p[0] < 2**24:
            return mavlink.MAV_RESULT_DENIED, []
        msg_id = int(p[0])
        if msg_id == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return mavlink.MAV_RESULT_ACCEPTED, [self.telemetry.autopilot_version(self.system_id)]
        msg = self.telemetry.message(msg_id, self.vehicle.snapshot())
        if msg is None:
            return mavlink.MAV_RESULT_UNSUPPORTED, []
        return mavlink.MAV_RESULT_ACCEPTED, [msg]

    def _home(self, p: list[float], frame: int) -> tuple[int, list[Message]]:
        return self._request_message([float(mavlink.MAVLINK_MSG_ID_HOME_POSITION)], frame)

    def _capabilities(self, p: list[float], frame: int) -> tuple[int, list[Message]]:
        return mavlink.MAV_RESULT_ACCEPTED, [self.telemetry.autopilot_version(self.system_id)]

    def _set_current(self, p: list[float], frame: int) -> tuple[int, list[Message]]:
        if not _finite(p[0]) or not 0 <= p[0] < 65536:
            return mavlink.MAV_RESULT_DENIED, []
        result = self.vehicle.set_current(int(p[0]))
        return _RESULT[result], [self.telemetry.mission_current(self.vehicle.snapshot())]

    _handlers: dict[int, Callable[[Commands, list[float], int], tuple[int, list[Message]]]] = {
        MavCmd.COMPONENT_ARM_DISARM: _arm,
        MavCmd.NAV_TAKEOFF: _takeoff,
        MavCmd.DO_SET_MODE: _set_mode,
        MavCmd.MISSION_START: _mission_start,
        MavCmd.NAV_RETURN_TO_LAUNCH: _rtl,
        MavCmd.NAV_LAND: _land,
        MavCmd.DO_REPOSITION: _reposition,
        MavCmd.SET_MESSAGE_INTERVAL: _message_interval,
        MavCmd.REQUEST_MESSAGE: _request_message,
        CMD_GET_HOME_POSITION: _home,
        CMD_REQUEST_AUTOPILOT_CAPABILITIES: _capabilities,
        CMD_DO_SET_MISSION_CURRENT: _set_current,
    }
