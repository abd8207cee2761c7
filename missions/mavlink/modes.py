"""Flight-mode numbers on the wire, as each autopilot defines them.

PX4 packs ``main << 16 | sub << 24`` into HEARTBEAT.custom_mode (px4_custom_mode.h), and
DO_SET_MODE carries main in param2 and sub in param3. ArduPilot Copter sends its plain mode
number (ArduCopter/mode.h) in custom_mode and in DO_SET_MODE's param2.

``Mode`` names the modes the replanning loop flies in, and the tables below say how each
autopilot spells them, both ways. What each side adds is its own: which Copter mode the agent
asks for to hold (``onboard/link/modes.py``: BRAKE) and which the simulator reports for its hold
and also takes as one (``mavlink_sim/endpoint/modes.py``: LOITER; GUIDED).
"""

from __future__ import annotations

from enum import IntEnum, StrEnum

MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_AUTOPILOT_ARDUPILOTMEGA = 3


class Px4Main(IntEnum):
    POSCTL = 3
    AUTO = 4


class Px4AutoSub(IntEnum):
    TAKEOFF = 2
    LOITER = 3
    MISSION = 4
    RTL = 5
    LAND = 6


class CopterMode(IntEnum):
    AUTO = 3
    GUIDED = 4
    LOITER = 5
    RTL = 6
    LAND = 9
    POSHOLD = 16
    BRAKE = 17


def px4_custom_mode(main: int, sub: int = 0) -> int:
    return (int(main) << 16) | (int(sub) << 24)


def px4_main_sub(custom_mode: int) -> tuple[int, int]:
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF


class Mode(StrEnum):
    """The modes the replanning loop commands or must recognise."""

    HOLD = "HOLD"
    MISSION = "MISSION"
    RTL = "RTL"
    LAND = "LAND"
    TAKEOFF = "TAKEOFF"
    MANUAL = "MANUAL"  # anything the loop does not fly in (position control, stabilised, ...)


# PX4: every mode the loop flies is a sub-mode of AUTO.
PX4_AUTO_SUB: dict[Mode, Px4AutoSub] = {
    Mode.TAKEOFF: Px4AutoSub.TAKEOFF, Mode.HOLD: Px4AutoSub.LOITER,
    Mode.MISSION: Px4AutoSub.MISSION, Mode.RTL: Px4AutoSub.RTL, Mode.LAND: Px4AutoSub.LAND,
}
PX4_MODE_OF_SUB: dict[int, Mode] = {int(sub): mode for mode, sub in PX4_AUTO_SUB.items()}

# ArduPilot Copter as read back: LOITER, POSHOLD and BRAKE all hover in place.
COPTER_MODE_READ: dict[int, Mode] = {
    CopterMode.AUTO: Mode.MISSION, CopterMode.LOITER: Mode.HOLD, CopterMode.RTL: Mode.RTL,
    CopterMode.LAND: Mode.LAND, CopterMode.POSHOLD: Mode.HOLD, CopterMode.BRAKE: Mode.HOLD,
}
