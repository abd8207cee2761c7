"""The simulator's physics requirements, checked on the shipped scenarios with the truth model."""

from __future__ import annotations

import pytest

from missions.loader import load_scenario
from mavlink_sim.headless import HeadlessRun, run_headless
from mavlink_sim.vehicle.records import Result
from mavlink_sim.vehicle.world import world_for


@pytest.mark.parametrize("name", ["default", "figure5", "harder"])
def test_without_a_fault_every_trajectory_completes_with_margin(name: str) -> None:
    """At 80 past flights and 3.5 N wind, each default trajectory lands at base with at least
    a quarter of its flight time still in the pack (hover load)."""
    scenario = load_scenario(name)
    world = world_for(scenario, fault=False, past_flights=80, wind_force_n=3.5)
    out = run_headless(scenario, seed=0, world=world).outcome
    assert out.result is Result.LANDED_AT_BASE, out.reason
    assert out.waypoints == scenario.waypoint_ids
    assert out.flight_left_s > 0.25 * out.flight_time_s


def test_default_fault_without_replanning_fails_after_the_waypoints(
        default_fault_flight: HeadlessRun) -> None:
    """The paper's Figure 4 (left): all 12 waypoints reached, then cut-off short of base."""
    scenario = load_scenario("default")
    out = default_fault_flight.outcome
    assert out.result is Result.FAILED and "cut-off" in out.reason
    assert out.waypoints == scenario.waypoint_ids
    assert out.distance_to_base_m > 5.0
    assert out.fault_onset_s == pytest.approx(207.0, abs=0.2)


def test_default_fault_flight_is_repeatable(default_fault_flight: HeadlessRun) -> None:
    """The same seed flies the same flight, to the same outcome."""
    again = run_headless(load_scenario("default"), seed=0)
    assert again.outcome == default_fault_flight.outcome
