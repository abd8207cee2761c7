"""Flight modes on the wire: PX4 (main/sub in custom_mode) and ArduPilot Copter mode numbers.

PX4 puts ``main << 16 | sub << 24`` in HEARTBEAT.custom_mode and DO_SET_MODE carries main in
param2 and sub in param3. ArduPilot Copter sends the plain mode number, in param2. Several
ArduPilot modes mean "hover here" to this vehicle (LOITER, BRAKE, POSHOLD, GUIDED): MAVSDK 4.1
asks for BRAKE on hold, mavsdk_server 4.0.5 for LOITER (see notes/mavlink-clients.md).
"""

from __future__ import annotations

from missions.items import Flavour
from mavlink_sim.vehicle_records import FlightMode

PX4_MAIN_AUTO = 4
PX4_MAIN_POSCTL = 3
PX4_AUTO_SUB = {
    FlightMode.TAKEOFF: 2, FlightMode.HOLD: 3, FlightMode.MISSION: 4, FlightMode.RTL: 5,
    FlightMode.LAND: 6,
}
_PX4_FROM_SUB = {sub: mode for mode, sub in PX4_AUTO_SUB.items()}

COPTER = {
    FlightMode.MISSION: 3, FlightMode.TAKEOFF: 4, FlightMode.HOLD: 5, FlightMode.RTL: 6,
    FlightMode.LAND: 9,
}
_COPTER_FROM = {3: FlightMode.MISSION, 4: FlightMode.HOLD, 5: FlightMode.HOLD, 6: FlightMode.RTL,
                9: FlightMode.LAND, 16: FlightMode.HOLD, 17: FlightMode.HOLD}


def custom_mode(mode: FlightMode, flavour: Flavour) -> int:
    if flavour is Flavour.ARDUPILOT:
        return COPTER[mode]
    return (PX4_MAIN_AUTO << 16) | (PX4_AUTO_SUB[mode] << 24)


def mode_from_px4(main: int, sub: int) -> FlightMode | None:
    if main == PX4_MAIN_AUTO:
        return _PX4_FROM_SUB.get(sub)
    if main == PX4_MAIN_POSCTL:
        return FlightMode.HOLD  # position control with centred sticks hovers in place
    return None


def mode_from_custom(custom: int, flavour: Flavour) -> FlightMode | None:
    """The mode a SET_MODE custom_mode or a DO_SET_MODE names, or None if not flown here."""
    if flavour is Flavour.ARDUPILOT:
        return _COPTER_FROM.get(custom)
    return mode_from_px4((custom >> 16) & 0xFF, (custom >> 24) & 0xFF)


def mode_from_command(param2: float, param3: float, flavour: Flavour) -> FlightMode | None:
    """DO_SET_MODE's params (already checked finite) as a mode."""
    if flavour is Flavour.ARDUPILOT:
        return _COPTER_FROM.get(int(param2))
    return mode_from_px4(int(param2), int(param3))
