"""Flight modes on the wire, both ways: PX4 custom modes and ArduPilot Copter mode numbers.

PX4 packs ``main << 16 | sub << 24`` into HEARTBEAT.custom_mode, and DO_SET_MODE carries main in
param2 and sub in param3 (as MAVSDK sends it). ArduPilot Copter uses a plain mode number in
param2; several of its modes hover in place, and all of them read back as HOLD.
"""

from __future__ import annotations

from enum import StrEnum


class Autopilot(StrEnum):
    PX4 = "px4"
    ARDUPILOT = "ardupilot"


class Mode(StrEnum):
    """The modes the agent commands or must recognise (TelemetrySample.mode's values)."""

    HOLD = "HOLD"
    MISSION = "MISSION"
    RTL = "RTL"
    LAND = "LAND"
    TAKEOFF = "TAKEOFF"
    MANUAL = "MANUAL"  # anything we do not fly in (position control, stabilised, ...)


MAV_AUTOPILOT_ARDUPILOTMEGA = 3
CUSTOM_MODE_ENABLED = 1
PX4_MAIN_POSCTL = 3
PX4_MAIN_AUTO = 4
_PX4_AUTO_SUB = {Mode.TAKEOFF: 2, Mode.HOLD: 3, Mode.MISSION: 4, Mode.RTL: 5, Mode.LAND: 6}
_PX4_FROM_SUB = {sub: mode for mode, sub in _PX4_AUTO_SUB.items()}
# Hold is BRAKE (17): it stops and keeps position whatever the sticks say. LOITER (5), which
# mavsdk_server asks for, follows the pilot's throttle: with no RC (a stick at minimum, as SITL
# starts) it descends and lands. LOITER and POSHOLD (16) still read back as HOLD.
_COPTER = {Mode.MISSION: 3, Mode.TAKEOFF: 4, Mode.HOLD: 17, Mode.RTL: 6, Mode.LAND: 9}
_COPTER_FROM = {3: Mode.MISSION, 5: Mode.HOLD, 6: Mode.RTL, 9: Mode.LAND, 16: Mode.HOLD,
                17: Mode.HOLD}


def autopilot_of(heartbeat_autopilot: int) -> Autopilot:
    """ArduPilot numbering only when the heartbeat says so; PX4's otherwise."""
    if heartbeat_autopilot == MAV_AUTOPILOT_ARDUPILOTMEGA:
        return Autopilot.ARDUPILOT
    return Autopilot.PX4


def decode_mode(custom_mode: int, autopilot: Autopilot) -> Mode:
    if autopilot is Autopilot.ARDUPILOT:
        return _COPTER_FROM.get(int(custom_mode), Mode.MANUAL)
    main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
    if main == PX4_MAIN_AUTO:
        return _PX4_FROM_SUB.get(sub, Mode.MANUAL)
    return Mode.MANUAL


def set_mode_params(mode: Mode, autopilot: Autopilot) -> tuple[float, float, float]:
    """DO_SET_MODE (param1, param2, param3) that asks for ``mode``."""
    if mode is Mode.MANUAL:
        raise ValueError("the agent never commands a manual mode")
    if autopilot is Autopilot.ARDUPILOT:
        return float(CUSTOM_MODE_ENABLED), float(_COPTER[mode]), 0.0
    return float(CUSTOM_MODE_ENABLED), float(PX4_MAIN_AUTO), float(_PX4_AUTO_SUB[mode])
