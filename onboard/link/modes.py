"""Flight modes on the wire, both ways: PX4 custom modes and ArduPilot Copter mode numbers.

PX4 packs ``main << 16 | sub << 24`` into HEARTBEAT.custom_mode, and DO_SET_MODE carries main in
param2 and sub in param3 (as MAVSDK sends it). ArduPilot Copter uses a plain mode number in
param2; several of its modes hover in place, and all of them read back as HOLD.
"""

from __future__ import annotations

from enum import StrEnum

from missions.mavlink.modes import (
    COPTER_MODE_READ, MAV_AUTOPILOT_ARDUPILOTMEGA, MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    PX4_AUTO_SUB, PX4_MODE_OF_SUB, CopterMode, Mode, Px4Main, px4_main_sub,
)

__all__ = ["Autopilot", "Mode", "autopilot_of", "decode_mode", "set_mode_params"]


class Autopilot(StrEnum):
    PX4 = "px4"
    ARDUPILOT = "ardupilot"


# Hold is BRAKE: it stops and keeps position whatever the sticks say. LOITER, which
# mavsdk_server asks for, follows the pilot's throttle: with no RC (a stick at minimum, as SITL
# starts) it descends and lands. LOITER and POSHOLD still read back as HOLD.
_COPTER = {Mode.MISSION: CopterMode.AUTO, Mode.TAKEOFF: CopterMode.GUIDED,
           Mode.HOLD: CopterMode.BRAKE, Mode.RTL: CopterMode.RTL, Mode.LAND: CopterMode.LAND}


def autopilot_of(heartbeat_autopilot: int) -> Autopilot:
    """ArduPilot numbering only when the heartbeat says so; PX4's otherwise."""
    if heartbeat_autopilot == MAV_AUTOPILOT_ARDUPILOTMEGA:
        return Autopilot.ARDUPILOT
    return Autopilot.PX4


def decode_mode(custom_mode: int, autopilot: Autopilot) -> Mode:
    if autopilot is Autopilot.ARDUPILOT:
        return COPTER_MODE_READ.get(int(custom_mode), Mode.MANUAL)
    main, sub = px4_main_sub(custom_mode)
    if main == Px4Main.AUTO:
        return PX4_MODE_OF_SUB.get(sub, Mode.MANUAL)
    return Mode.MANUAL


def set_mode_params(mode: Mode, autopilot: Autopilot) -> tuple[float, float, float]:
    """DO_SET_MODE (param1, param2, param3) that asks for ``mode``."""
    if mode is Mode.MANUAL:
        raise ValueError("the agent never commands a manual mode")
    if autopilot is Autopilot.ARDUPILOT:
        return float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(_COPTER[mode]), 0.0
    return (float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(Px4Main.AUTO),
            float(PX4_AUTO_SUB[mode]))
