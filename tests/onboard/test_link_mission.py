"""Mission rows -> the monitor's items (positions ENU about home, dwells) and leg budgets."""

from __future__ import annotations

import math

import pytest

from missions.items import Flavour, mission_to_rows
from missions.loader import load_scenario
from missions.performance import PLANNER_ESTIMATE
from missions.plan_items import home_of
from missions.scenario import Scenario
from onboard.estimators.auxiliary import LegBudget
from onboard.link.mission import item_plans, model_budgets, vehicle_mission
from onboard.telemetry import Home


def _original(scenario: Scenario) -> tuple[list, Home]:  # type: ignore[type-arg]
    from missions.plan_items import original_mission

    planned = original_mission(scenario)
    home = home_of(scenario.environment)
    return mission_to_rows(planned.mission, Flavour.PX4), Home(
        lat_deg=home.lat_deg, lon_deg=home.lon_deg, alt_amsl_m=home.alt_amsl_m)


def test_items_follow_the_environment_positions(default_scenario: Scenario) -> None:
    """Each waypoint item lands where the environment has it (relative to base), with its dwell."""
    rows, home = _original(default_scenario)
    items = item_plans(rows, home)
    assert len(items) == len(rows)
    env = default_scenario.environment
    base = env.base.enu_m
    dwelling = [i for i in items if i.dwell_s > 0]
    assert dwelling, "the original mission holds at its waypoints"
    for item in dwelling:
        nearest = min(float(math.dist(item.position_enu_m, tuple(w.enu_m - base)))
                      for w in env.waypoints)
        assert nearest < 0.05
    assert items[0].position_enu_m[:2] == pytest.approx((0.0, 0.0), abs=0.01)  # take-off
    assert items[-1].position_enu_m == pytest.approx((0.0, 0.0, 0.0), abs=0.01)  # land at base


def test_model_budgets_unless_the_gcs_sent_some_for_this_mission(
        default_scenario: Scenario) -> None:
    """Budgets come from the performance model; GCS budgets of the right length replace them."""
    rows, home = _original(default_scenario)
    mine = vehicle_mission(rows, home, PLANNER_ESTIMATE, flavour="px4")
    assert not mine.budgets_from_gcs and len(mine.budgets) == len(rows)
    assert sum(b.time_s for b in mine.budgets) == pytest.approx(1200, rel=0.25)
    theirs = tuple(LegBudget(time_s=1.0, energy_wh=0.1) for _ in rows)
    assert vehicle_mission(rows, home, PLANNER_ESTIMATE, flavour="px4", gcs_budgets=theirs).budgets_from_gcs
    assert not vehicle_mission(rows, home, PLANNER_ESTIMATE, flavour="px4",
                               gcs_budgets=theirs[:-1]).budgets_from_gcs


def test_rows_without_a_position_stay_where_the_last_one_ended() -> None:
    """A DO_CHANGE_SPEED between waypoints is a zero-length leg; RTL ends at home."""
    from missions.commands import MavCmd, MavFrame
    from missions.mission import Mission, MissionItem

    scenario = load_scenario("default")
    _, home = _original(scenario)
    wp = MissionItem(command=MavCmd.NAV_WAYPOINT, frame=MavFrame.GLOBAL_RELATIVE_ALT,
                     x=home.lat_deg + 0.001, y=home.lon_deg, z=20.0)
    speed = MissionItem(command=MavCmd.DO_CHANGE_SPEED, frame=MavFrame.MISSION, param2=3.0)
    rtl = MissionItem(command=MavCmd.NAV_RETURN_TO_LAUNCH, frame=MavFrame.MISSION)
    rows = mission_to_rows(Mission(items=(wp, speed, rtl)), Flavour.PX4)
    a, b, c = item_plans(rows, home)
    assert a.position_enu_m == b.position_enu_m and a.position_enu_m[1] == pytest.approx(111.2,
                                                                                          abs=0.5)
    assert c.position_enu_m == (0.0, 0.0, 0.0)


def test_the_leg_resumed_on_is_budgeted_from_where_the_vehicle_is(
        default_scenario: Scenario) -> None:
    """A replanned mission is flown from the hover point: leg ``resume_seq`` starts there, not at
    home (or the item before it); every other leg is unchanged."""
    rows, home = _original(default_scenario)
    items = item_plans(rows, home)
    seq = 3
    here = (items[seq].position_enu_m[0] + 240.0, items[seq].position_enu_m[1],
            items[seq].position_enu_m[2])
    mine = vehicle_mission(rows, home, PLANNER_ESTIMATE, flavour="px4", resume_seq=seq, resume_from_enu_m=here)
    plain = vehicle_mission(rows, home, PLANNER_ESTIMATE, flavour="px4")
    want_s = 240.0 / PLANNER_ESTIMATE.cruise_speed_m_s + items[seq].dwell_s
    assert mine.budgets[seq].time_s == pytest.approx(want_s, rel=0.01)
    assert mine.budgets[:seq] + mine.budgets[seq + 1:] == plain.budgets[:seq] + plain.budgets[seq + 1:]


def test_without_a_resume_point_the_first_leg_starts_at_home(default_scenario: Scenario) -> None:
    """The original mission (no resume point) keeps its first leg from the launch point."""
    rows, home = _original(default_scenario)
    items = item_plans(rows, home)
    assert vehicle_mission(rows, home, PLANNER_ESTIMATE, flavour="px4").budgets == model_budgets(
        items, (0.0, 0.0, 0.0), PLANNER_ESTIMATE)


def test_only_landings_and_rtl_are_flown_at_altitude_then_down() -> None:
    """NAV_LAND and RTL items are marked as landings (transit, then descent); waypoints not."""
    from missions.commands import MavCmd, MavFrame
    from missions.mission import Mission, MissionItem

    _, home = _original(load_scenario("default"))
    wp = MissionItem(command=MavCmd.NAV_WAYPOINT, frame=MavFrame.GLOBAL_RELATIVE_ALT,
                     x=home.lat_deg + 0.001, y=home.lon_deg, z=20.0)
    land = MissionItem(command=MavCmd.NAV_LAND, frame=MavFrame.GLOBAL_RELATIVE_ALT,
                       x=home.lat_deg, y=home.lon_deg, z=0.0)
    rtl = MissionItem(command=MavCmd.NAV_RETURN_TO_LAUNCH, frame=MavFrame.MISSION)
    rows = mission_to_rows(Mission(items=(wp, land, rtl)), Flavour.PX4)
    assert [i.lands for i in item_plans(rows, home)] == [False, True, True]
