"""Flight modes on the wire, per flavour."""

from __future__ import annotations

import pytest

from missions.items import Flavour
from mavlink_sim.endpoint.modes import custom_mode, mode_from_command, mode_from_custom
from mavlink_sim.vehicle.records import FlightMode


def test_px4_hold_is_auto_loiter() -> None:
    """PX4 HOLD is main 4 (AUTO) sub 3 (LOITER): custom_mode 0x03040000."""
    assert custom_mode(FlightMode.HOLD, Flavour.PX4) == 0x03040000


@pytest.mark.parametrize("mode", list(FlightMode))
@pytest.mark.parametrize("flavour", list(Flavour))
def test_custom_mode_round_trips(mode: FlightMode, flavour: Flavour) -> None:
    """What the heartbeat reports decodes back to the same mode (TAKEOFF aside on ArduPilot,
    which takes off in GUIDED and reads back as hold)."""
    back = mode_from_custom(custom_mode(mode, flavour), flavour)
    expected = FlightMode.HOLD if (flavour, mode) == (Flavour.ARDUPILOT, FlightMode.TAKEOFF) \
        else mode
    assert back is expected


@pytest.mark.parametrize("number", [5, 17, 16, 4])
def test_ardupilot_hover_modes_mean_hold(number: int) -> None:
    """LOITER, BRAKE, POSHOLD and GUIDED all hover in place."""
    assert mode_from_command(float(number), 0.0, Flavour.ARDUPILOT) is FlightMode.HOLD


def test_px4_manual_modes_are_not_flown() -> None:
    """MANUAL (main 1) is not a mode this vehicle has."""
    assert mode_from_command(1.0, 0.0, Flavour.PX4) is None
