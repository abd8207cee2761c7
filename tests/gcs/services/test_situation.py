"""From a request to the planner's situation: limits, margin, condition, mission view."""

from __future__ import annotations

import dataclasses

import pytest

from gcs.link.messages import ReceivedRequest
from gcs.services.situation import (
    PlanSettings,
    condition_of,
    margin_frac,
    mission_view,
    planning_limits,
)
from gcs.services.store import MissionRecord
from missions.items import Flavour
from missions.mavlink.identity import AGENT_COMPONENT_ID
from missions.performance import PLANNER_ESTIMATE, hover_power_w
from missions.scenario import Scenario

REQ = ReceivedRequest(
    system_id=1, component_id=AGENT_COMPONENT_ID, request_id=1, time_boot_ms=0, lat_deg=47.4,
    lon_deg=8.5,
    alt_amsl_m=518.0, next_seq=5, remaining_distance_m=2000.0, remaining_distance_std_m=0.0,
    remaining_flight_time_s=600.0, remaining_flight_time_std_s=0.0, remaining_energy_wh=40.0,
    remaining_energy_std_wh=0.0, fault_type=2, fault_magnitude=3.0, wind_north_m_s=1.0,
    wind_east_m_s=-2.0, speed_factor=0.8, parasitic_power_w=30.0)


def test_limits_subtract_hover_for_deadline_and_round_trip_then_apply_margin() -> None:
    """time/energy lose (deadline + round trip) of hover at the degraded hover power; all
    three shrink by the margin."""
    settings = PlanSettings(deadline_s=1.5, round_trip_s=2.0)
    cond = condition_of(REQ)
    limits = planning_limits(REQ, params=PLANNER_ESTIMATE, condition=cond, settings=settings,
                             margin=0.1)
    hover_wh = hover_power_w(PLANNER_ESTIMATE, cond) * 3.5 / 3600
    assert limits.distance_m == pytest.approx(2000 * 0.9)
    assert limits.time_s == pytest.approx((600 - 3.5) * 0.9)
    assert limits.energy_wh == pytest.approx((40 - hover_wh) * 0.9)


def test_limits_also_subtract_the_hover_through_the_upload() -> None:
    """A 40 s upload with its readback (the measured round trip's share) is hovered too:
    time loses 1.5 + 2 + 40 s."""
    settings = PlanSettings(deadline_s=1.5, round_trip_s=2.0)
    limits = planning_limits(REQ, params=PLANNER_ESTIMATE, condition=condition_of(REQ),
                             settings=settings, margin=0.1, transfer_s=40.0)
    assert limits.time_s == pytest.approx((600 - 43.5) * 0.9)


def test_condition_carries_wind_speed_factor_and_parasitic_power() -> None:
    """The request's degraded performance becomes the planner's FlightCondition."""
    c = condition_of(REQ)
    assert (c.wind_north_m_s, c.wind_east_m_s, c.speed_factor, c.extra_power_w) == (
        1.0, -2.0, 0.8, 30.0)


def test_margin_is_never_below_the_agents(default_scenario: Scenario) -> None:
    """A GCS margin smaller than the agent's is raised to the agent's."""
    agent = default_scenario.replanning.agent_margin_frac
    assert margin_frac(PlanSettings(margin_frac=0.0), default_scenario) == agent
    assert margin_frac(PlanSettings(margin_frac=0.3), default_scenario) == 0.3


def test_mission_view_through_a_replanned_mission(default_scenario: Scenario) -> None:
    """After a replan, reached = before + rows passed; ahead = only originals still to come."""
    w = default_scenario.waypoint_ids
    record = MissionRecord(system_id=1, flavour=Flavour.PX4, scenario="default", crc32=0,
                           waypoint_of_row=(w[4], None, "ALT1", w[6], None, w[7], None),
                           reached_before=w[:3], kind="replan")
    reached, ahead = mission_view(default_scenario, record, next_seq=3)
    assert reached == (*w[:3], w[4], "ALT1")
    assert ahead == (w[6], w[7])


def test_hover_at_a_waypoint_counts_it_reached(default_scenario: Scenario) -> None:
    """next_seq just past a waypoint's row: that waypoint is reached, not ahead."""
    w = default_scenario.waypoint_ids
    record = MissionRecord(system_id=1, flavour=Flavour.PX4, scenario="default", crc32=0,
                           waypoint_of_row=(None, w[0], w[1], None), reached_before=(),
                           kind="original")
    reached, ahead = mission_view(default_scenario, record, next_seq=2)
    assert reached == (w[0],) and ahead == (w[1],)


@pytest.mark.parametrize("bad", [{"deadline_s": 0.0}, {"margin_frac": 1.0},
                                 {"round_trip_s": -1.0}])
def test_plan_settings_reject_bad_values(bad: dict[str, float]) -> None:
    """Deadline > 0, margin in [0, 1), round trip >= 0."""
    with pytest.raises(ValueError):
        dataclasses.replace(PlanSettings(), **bad)
