"""The flight-mode numbers agree with pymavlink's own tables of ArduCopter and PX4 modes."""

from __future__ import annotations

from pymavlink import mavutil

from missions.mavlink.modes import CopterMode, Px4AutoSub, Px4Main, px4_custom_mode, px4_main_sub


def test_copter_mode_numbers_are_arducopters() -> None:
    assert {mode.name: int(mode) for mode in CopterMode} == {
        name: number for number, name in mavutil.mode_mapping_acm.items()
        if name in CopterMode.__members__}


def test_px4_auto_modes_are_px4s_main_and_sub_numbers() -> None:
    """pymavlink's px4_map gives (base flags, main, sub) per mode name."""
    names = {"LOITER": Px4AutoSub.LOITER, "MISSION": Px4AutoSub.MISSION, "RTL": Px4AutoSub.RTL,
             "LAND": Px4AutoSub.LAND, "TAKEOFF": Px4AutoSub.TAKEOFF}
    for name, sub in names.items():
        assert mavutil.px4_map[name][1:] == (Px4Main.AUTO, sub), name
    assert mavutil.px4_map["POSCTL"][1] == Px4Main.POSCTL


def test_a_px4_custom_mode_unpacks_to_its_main_and_sub() -> None:
    custom = px4_custom_mode(Px4Main.AUTO, Px4AutoSub.MISSION)
    assert custom == (4 << 16) | (4 << 24)
    assert px4_main_sub(custom) == (Px4Main.AUTO, Px4AutoSub.MISSION)
