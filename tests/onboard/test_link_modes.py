"""Flight modes both ways: PX4 custom modes and ArduPilot Copter numbers."""

from __future__ import annotations

import pytest

from onboard.link.modes import Autopilot, Mode, autopilot_of, decode_mode, set_mode_params


@pytest.mark.parametrize("mode", [Mode.HOLD, Mode.MISSION, Mode.RTL, Mode.LAND])
def test_px4_command_reads_back_as_the_same_mode(mode: Mode) -> None:
    """DO_SET_MODE's main/sub, packed as PX4 reports them in HEARTBEAT, decode to the mode."""
    p1, main, sub = set_mode_params(mode, Autopilot.PX4)
    assert p1 == 1.0 and main == 4.0
    assert decode_mode((int(main) << 16) | (int(sub) << 24), Autopilot.PX4) is mode


def test_px4_hold_is_auto_loiter_as_mavsdk_sends_it() -> None:
    """Hold is custom mode 0x03040000, the value MAVSDK's action.hold() produces."""
    _, main, sub = set_mode_params(Mode.HOLD, Autopilot.PX4)
    assert (int(main) << 16) | (int(sub) << 24) == 0x03040000


def test_ardupilot_numbers_follow_the_heartbeat() -> None:
    """An ArduPilot heartbeat switches to Copter numbers; BRAKE and LOITER both read as HOLD."""
    autopilot = autopilot_of(3)
    assert autopilot is Autopilot.ARDUPILOT and autopilot_of(12) is Autopilot.PX4
    assert set_mode_params(Mode.RTL, autopilot) == (1.0, 6.0, 0.0)
    assert decode_mode(17, autopilot) is Mode.HOLD and decode_mode(5, autopilot) is Mode.HOLD


def test_position_control_is_not_a_mode_the_agent_flies() -> None:
    """PX4 POSCTL decodes as MANUAL, and MANUAL cannot be commanded."""
    assert decode_mode(3 << 16, Autopilot.PX4) is Mode.MANUAL
    with pytest.raises(ValueError):
        set_mode_params(Mode.MANUAL, Autopilot.PX4)


def test_ardupilot_hold_is_brake_which_ignores_the_sticks() -> None:
    """Copter hold is BRAKE (17), not LOITER (5): LOITER descends with the throttle at minimum."""
    assert set_mode_params(Mode.HOLD, Autopilot.ARDUPILOT) == (1.0, 17.0, 0.0)
