"""What each autopilot flavour keeps of a mission item, and the canonical form compared on it."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from missions.commands import MavCmd, MavFrame
from missions.items import Flavour, ItemRow, mission_to_rows, rows_crc32, same_mission
from missions.mission import GeoPoint, Mission, MissionItem, waypoint
from missions.stored import canonical_rows, stored_row

HOME = GeoPoint(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)


def _mission(hold_s: float = 85.3) -> Mission:
    return Mission(home=HOME, items=(
        MissionItem(command=MavCmd.NAV_TAKEOFF, frame=MavFrame.GLOBAL_RELATIVE_ALT,
                    param4=math.nan, x=HOME.lat_deg, y=HOME.lon_deg, z=30.0),
        waypoint(lat_deg=47.3978123, lon_deg=8.5456789, alt_rel_m=30.123, hold_s=hold_s),
        MissionItem(command=MavCmd.NAV_WAYPOINT, frame=MavFrame.GLOBAL_RELATIVE_ALT,
                    param1=0.0, param2=2.0, param3=0.0, param4=-10.0,
                    x=47.3979, y=8.5460, z=25.5),
        MissionItem(command=MavCmd.NAV_LAND, frame=MavFrame.GLOBAL_RELATIVE_ALT,
                    param4=math.nan, x=HOME.lat_deg, y=HOME.lon_deg, z=0.0),
    ))


def _readback(rows: list[ItemRow], flavour: Flavour, home: GeoPoint | None = None) -> list[ItemRow]:
    back = [stored_row(r, flavour) for r in rows]
    if flavour is Flavour.ARDUPILOT and home is not None:
        back[0] = replace(back[0], x=round(home.lat_deg * 1e7), y=round(home.lon_deg * 1e7),
                          z=float(home.alt_amsl_m))
    return back


@pytest.mark.parametrize("flavour", list(Flavour))
def test_readback_is_not_bit_identical(flavour: Flavour) -> None:
    """An autopilot answers with other frames and zeroed params: a verbatim compare fails."""
    rows = mission_to_rows(_mission(), flavour)
    back = _readback(rows, flavour)
    assert not all(a.same_content(b) for a, b in zip(rows, back))


@pytest.mark.parametrize("flavour", list(Flavour))
def test_readback_keeps_the_canonical_mission(flavour: Flavour) -> None:
    """What the autopilot kept is the mission that was sent, and the CRC32 says so too."""
    rows = mission_to_rows(_mission(), flavour)
    back = _readback(rows, flavour)
    assert same_mission(back, rows, flavour)
    assert rows_crc32(back, flavour) == rows_crc32(rows, flavour)


def test_ardupilot_home_row_is_rewritten_by_the_vehicle() -> None:
    """ArduPilot answers row 0 with its own home; the mission is still the same one."""
    rows = mission_to_rows(_mission(), Flavour.ARDUPILOT)
    elsewhere = GeoPoint(lat_deg=47.4, lon_deg=8.55, alt_amsl_m=501.2)
    assert same_mission(_readback(rows, Flavour.ARDUPILOT, elsewhere), rows, Flavour.ARDUPILOT)


@pytest.mark.parametrize("flavour", list(Flavour))
def test_a_moved_waypoint_is_caught(flavour: Flavour) -> None:
    """A position 1e-7 degrees away is another mission in either flavour."""
    rows = mission_to_rows(_mission(), flavour)
    back = _readback(rows, flavour)
    back[2] = replace(back[2], y=back[2].y + 1)
    assert not same_mission(back, rows, flavour)


@pytest.mark.parametrize("flavour", list(Flavour))
def test_another_command_is_caught(flavour: Flavour) -> None:
    """A waypoint that came back as a loiter is another mission."""
    rows = mission_to_rows(_mission(), flavour)
    back = _readback(rows, flavour)
    back[2] = replace(back[2], command=int(MavCmd.NAV_LOITER_TIME))
    assert not same_mission(back, rows, flavour)


@pytest.mark.parametrize("flavour", list(Flavour))
def test_a_centimetre_of_altitude_is_caught(flavour: Flavour) -> None:
    """Altitude is compared to the centimetre."""
    rows = mission_to_rows(_mission(), flavour)
    back = _readback(rows, flavour)
    back[2] = replace(back[2], z=back[2].z + 0.01)
    assert not same_mission(back, rows, flavour)


def test_px4_keeps_a_fractional_dwell() -> None:
    """PX4 stores the hold time as a float: 85.3 s and 85.4 s differ."""
    rows = mission_to_rows(_mission(85.3), Flavour.PX4)
    other = mission_to_rows(_mission(85.4), Flavour.PX4)
    assert not same_mission(_readback(other, Flavour.PX4), rows, Flavour.PX4)


def test_ardupilot_keeps_whole_seconds_of_dwell() -> None:
    """ArduCopter stores the hold time in whole seconds: 85.3 and 85.6 are one mission to it,
    85 and 86 are two."""
    a = mission_to_rows(_mission(85.3), Flavour.ARDUPILOT)
    assert same_mission(mission_to_rows(_mission(85.6), Flavour.ARDUPILOT), a, Flavour.ARDUPILOT)
    assert not same_mission(mission_to_rows(_mission(86.0), Flavour.ARDUPILOT), a,
                            Flavour.ARDUPILOT)


def test_px4_yaw_is_compared_wrapped() -> None:
    """PX4 keeps yaw wrapped to [0, 360): -10 degrees reads back as 350."""
    rows = mission_to_rows(_mission(), Flavour.PX4)
    back = [stored_row(r, Flavour.PX4) for r in rows]
    assert back[2].param4 == pytest.approx(350.0, abs=1e-3)
    assert canonical_rows(back, "px4")[2] == canonical_rows(rows, "px4")[2]


def test_ardupilot_ignores_params_it_does_not_store() -> None:
    """ArduCopter keeps no acceptance radius: a changed param2 is the same mission to it."""
    rows = mission_to_rows(_mission(), Flavour.ARDUPILOT)
    other = [*rows[:2], replace(rows[2], param2=7.0), *rows[3:]]
    assert same_mission(other, rows, Flavour.ARDUPILOT)
    assert not same_mission(other, rows, Flavour.PX4)


_LAT = st.integers(min_value=-900_000_000, max_value=900_000_000)
_LON = st.integers(min_value=-1_800_000_000, max_value=1_800_000_000)


@settings(max_examples=200, deadline=None)
@given(lat=_LAT, lon=_LON, alt_m=st.floats(-500, 10_000, allow_nan=False),
       hold_s=st.floats(0, 3600, allow_nan=False), yaw=st.one_of(st.just(math.nan),
                                                                  st.floats(-720, 720)),
       flavour=st.sampled_from(list(Flavour)))
def test_any_waypoint_survives_its_autopilot(lat: int, lon: int, alt_m: float, hold_s: float,
                                             yaw: float, flavour: Flavour) -> None:
    """Whatever a waypoint holds, the readback of its flavour has its canonical form."""
    item = MissionItem(command=MavCmd.NAV_WAYPOINT, frame=MavFrame.GLOBAL_RELATIVE_ALT,
                       param1=hold_s, param2=2.0, param4=yaw, x=lat / 1e7, y=lon / 1e7, z=alt_m)
    rows = mission_to_rows(Mission(home=HOME, items=(item,)), flavour)
    assert same_mission(_readback(rows, flavour), rows, flavour)
