"""Stored mission rows as the vehicle flies them."""

from __future__ import annotations

import math

import pytest

from missions.commands import MavCmd, MavFrame
from missions.items import ItemRow, mission_to_rows
from missions.mission import Mission, MissionItem
from missions.scenario import Scenario
from mavlink_sim.plan import original_rows
from mavlink_sim.vehicle.nav_items import Step, to_nav_item, to_nav_items


def _row(**kw: object) -> ItemRow:
    base: dict[str, object] = dict(seq=0, frame=6, command=16, current=0, autocontinue=1,
                                   param1=0.0, param2=0.0, param3=0.0, param4=math.nan,
                                   x=473977420, y=85455940, z=30.0)
    base.update(kw)
    return ItemRow(**base)  # type: ignore[arg-type]


def test_original_mission_takes_off_visits_and_lands(default_scenario: Scenario) -> None:
    """Take-off first, NAV_LAND last, each trajectory waypoint holding its dwell."""
    env = default_scenario.environment
    items = to_nav_items(original_rows(default_scenario), env, home_at_seq0=False)
    assert items[0].step is Step.TAKEOFF and items[-1].step is Step.LAND
    holds = [i.hold_s for i in items if i.step is Step.WAYPOINT and i.hold_s > 0]
    assert holds == pytest.approx([env.dwell_s(w, 85.0) for w in default_scenario.waypoint_ids],
                                  abs=1e-3)


def test_waypoint_position_comes_back_in_enu(default_scenario: Scenario) -> None:
    """A waypoint's degE7 position maps to the environment's ENU metres within 2 cm."""
    env = default_scenario.environment
    w = env.waypoint("W08")
    lat, lon, _ = env.to_geodetic(w.enu_m)
    item = to_nav_item(_row(x=round(lat * 1e7), y=round(lon * 1e7), z=30.0), env)
    assert (item.east_m, item.north_m, item.up_m) == pytest.approx((w.east_m, w.north_m, 30.0),
                                                                   abs=0.02)


def test_ardupilot_home_row_is_not_flown(default_scenario: Scenario) -> None:
    """With home at seq 0 the first row is skipped and the mission starts at seq 1."""
    rows = tuple(original_rows(default_scenario, "ardupilot"))
    items = to_nav_items(rows, default_scenario.environment, home_at_seq0=True)
    assert items[0].step is Step.SKIP and items[1].step is Step.TAKEOFF


@pytest.mark.parametrize("row", [
    _row(command=2000),  # camera: not flown
    _row(frame=MavFrame.LOCAL_NED),
    _row(x=950000000),  # latitude 95 deg
])
def test_items_it_cannot_fly_are_skipped(default_scenario: Scenario, row: ItemRow) -> None:
    """Unknown commands, local frames and positions off the globe are stepped over."""
    assert to_nav_item(row, default_scenario.environment).step is Step.SKIP


def test_nan_altitude_keeps_the_current_one(default_scenario: Scenario) -> None:
    """z = NaN leaves the altitude to the vehicle."""
    assert math.isnan(to_nav_item(_row(z=math.nan), default_scenario.environment).up_m)


def test_amsl_frame_is_converted_to_relative(default_scenario: Scenario) -> None:
    """MAV_FRAME_GLOBAL altitude is above sea level: 518 m AMSL is 30 m above this home."""
    env = default_scenario.environment
    item = to_nav_item(_row(frame=MavFrame.GLOBAL_INT, z=env.origin.alt_amsl_m + 30.0), env)
    assert item.up_m == pytest.approx(30.0, abs=1e-3)


def test_speed_change_and_rtl_are_understood(default_scenario: Scenario) -> None:
    """DO_CHANGE_SPEED carries its speed; NAV_RETURN_TO_LAUNCH becomes RTL."""
    rows = mission_to_rows(Mission(items=(
        MissionItem(command=MavCmd.DO_CHANGE_SPEED, frame=MavFrame.MISSION, param2=4.0,
                    z=math.nan),
        MissionItem(command=MavCmd.NAV_RETURN_TO_LAUNCH, frame=MavFrame.MISSION),
    )))
    items = to_nav_items(tuple(rows), default_scenario.environment, home_at_seq0=False)
    assert items[0].step is Step.SPEED and items[0].speed_m_s == pytest.approx(4.0)
    assert items[1].step is Step.RTL
