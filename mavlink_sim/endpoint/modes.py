"""Flight modes on the wire: PX4 (main/sub in custom_mode) and ArduPilot Copter mode numbers.

PX4 puts ``main << 16 | sub << 24`` in HEARTBEAT.custom_mode and DO_SET_MODE carries main in
param2 and sub in param3. ArduPilot Copter sends the plain mode number, in param2. Several
ArduPilot modes mean "hover here" to this vehicle (LOITER, BRAKE, POSHOLD, GUIDED): MAVSDK 4.1
asks for BRAKE on hold, mavsdk_server 4.0.5 for LOITER.
"""

from __future__ import annotations

from mavlink_sim.vehicle.records import FlightMode
from missions.items import Flavour
from missions.mavlink.modes import (
    COPTER_MODE_READ, PX4_AUTO_SUB, PX4_MODE_OF_SUB, CopterMode, Mode, Px4Main, px4_custom_mode,
    px4_main_sub,
)


def _flight_mode(mode: Mode) -> FlightMode:
    return FlightMode(mode.value.lower())


def _wire_mode(mode: FlightMode) -> Mode:
    return Mode(mode.value.upper())


# What this vehicle reports (its hold is LOITER) and what it takes as a request: the Copter
# modes read back as the loop reads them, and GUIDED, in which this vehicle hovers, as a hold.
COPTER = {
    FlightMode.MISSION: CopterMode.AUTO, FlightMode.TAKEOFF: CopterMode.GUIDED,
    FlightMode.HOLD: CopterMode.LOITER, FlightMode.RTL: CopterMode.RTL,
    FlightMode.LAND: CopterMode.LAND,
}
_COPTER_FROM = {**{int(c): _flight_mode(m) for c, m in COPTER_MODE_READ.items()},
                int(CopterMode.GUIDED): FlightMode.HOLD}
_PX4_FROM_SUB = {sub: _flight_mode(m) for sub, m in PX4_MODE_OF_SUB.items()}


def custom_mode(mode: FlightMode, flavour: Flavour) -> int:
    if flavour is Flavour.ARDUPILOT:
        return int(COPTER[mode])
    return px4_custom_mode(Px4Main.AUTO, PX4_AUTO_SUB[_wire_mode(mode)])


def mode_from_px4(main: int, sub: int) -> FlightMode | None:
    if main == Px4Main.AUTO:
        return _PX4_FROM_SUB.get(sub)
    if main == Px4Main.POSCTL:
        return FlightMode.HOLD  # position control with centred sticks hovers in place
    return None


def mode_from_custom(custom: int, flavour: Flavour) -> FlightMode | None:
    """The mode a SET_MODE custom_mode or a DO_SET_MODE names, or None if not flown here."""
    if flavour is Flavour.ARDUPILOT:
        return _COPTER_FROM.get(custom)  # type: ignore[call-overload]
    return mode_from_px4(*px4_main_sub(custom))


def mode_from_command(param2: float, param3: float, flavour: Flavour) -> FlightMode | None:
    """DO_SET_MODE's params (already checked finite) as a mode."""
    if flavour is Flavour.ARDUPILOT:
        return _COPTER_FROM.get(int(param2))
    return mode_from_px4(int(param2), int(param3))
