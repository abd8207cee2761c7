"""Flight-mode numbers on the wire, as each autopilot defines them.

PX4 packs ``main << 16 | sub << 24`` into HEARTBEAT.custom_mode (px4_custom_mode.h), and
DO_SET_MODE carries main in param2 and sub in param3. ArduPilot Copter sends its plain mode
number (ArduCopter/mode.h) in custom_mode and in DO_SET_MODE's param2. What each side makes of
them (which modes count as a hold, what a request for one means) is its own: the simulator's
``mavlink_sim/endpoint/modes.py``, the agent's ``onboard/link/modes.py``.
"""

from __future__ import annotations

from enum import IntEnum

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
