"""Flight modes on the wire, both ways: PX4 custom modes and ArduPilot Copter mode numbers.

PX4 packs ``main << 16 | sub << 24`` into HEARTBEAT.custom_mode, and DO_SET_MODE carries main in
param2 and sub in param3 (as MAVSDK sends it). ArduPilot Copter uses a plain mode number in
param2; several of its modes hover in place, and all of them read back as HOLD.
"""

from __future__ import annotations

from enum import StrEnum

from missions.mavlink.modes import (
    MAV_AUTOPILOT_ARDUPILOTMEGA, MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, CopterMode, Px4AutoSub, Px4Main,
    px4_main_sub,
)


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


_PX4_AUTO_SUB = {Mode.TAKEOFF: Px4AutoSub.TAKEOFF, Mode.HOLD: Px4AutoSub.LOITER,
                 Mode.MISSION: Px4AutoSub.MISSION, Mode.RTL: Px4AutoSub.RTL,
                 Mode.LAND: Px4AutoSub.LAND}
_PX4_FROM_SUB = {int(sub): mode for mode, sub in _PX4_AUTO_SUB.items()}
# Hold is BRAKE: it stops and keeps position whatever the sticks say. LOITER, which
# mavsdk_server asks for, follows the pilot's throttle: with no RC (a stick at minimum, as SITL
# starts) it descends and lands. LOITER and POSHOLD still read back as HOLD.
_COPTER = {Mode.MISSION: CopterMode.AUTO, Mode.TAKEOFF: CopterMode.GUIDED,
           Mode.HOLD: CopterMode.BRAKE, Mode.RTL: CopterMode.RTL, Mode.LAND: CopterMode.LAND}
_COPTER_FROM = {CopterMode.AUTO: Mode.MISSION, CopterMode.LOITER: Mode.HOLD,
                CopterMode.RTL: Mode.RTL, CopterMode.LAND: Mode.LAND,
                CopterMode.POSHOLD: Mode.HOLD, CopterMode.BRAKE: Mode.HOLD}


def autopilot_of(heartbeat_autopilot: int) -> Autopilot:
    """ArduPilot numbering only when the heartbeat says so; PX4's otherwise."""
    if heartbeat_autopilot == MAV_AUTOPILOT_ARDUPILOTMEGA:
        return Autopilot.ARDUPILOT
    return Autopilot.PX4


def decode_mode(custom_mode: int, autopilot: Autopilot) -> Mode:
    if autopilot is Autopilot.ARDUPILOT:
        return _COPTER_FROM.get(int(custom_mode), Mode.MANUAL)  # type: ignore[call-overload]
    main, sub = px4_main_sub(custom_mode)
    if main == Px4Main.AUTO:
        return _PX4_FROM_SUB.get(sub, Mode.MANUAL)
    return Mode.MANUAL


def set_mode_params(mode: Mode, autopilot: Autopilot) -> tuple[float, float, float]:
    """DO_SET_MODE (param1, param2, param3) that asks for ``mode``."""
    if mode is Mode.MANUAL:
        raise ValueError("the agent never commands a manual mode")
    if autopilot is Autopilot.ARDUPILOT:
        return float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(_COPTER[mode]), 0.0
    return (float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(Px4Main.AUTO),
            float(_PX4_AUTO_SUB[mode]))
