"""In-process flights: the API campaigns drive without sockets."""

from __future__ import annotations

from collections.abc import Sequence

from missions.scenario import Scenario
from mavlink_sim.headless import run_headless
from mavlink_sim.vehicle.model import SimVehicle
from mavlink_sim.vehicle.records import Event, FlightMode, Result


def test_until_stops_a_flight_early(default_scenario: Scenario) -> None:
    """``until_s`` ends the run in flight: the outcome is not final yet."""
    run = run_headless(default_scenario, seed=0, until_s=100.0)
    assert run.outcome.result is Result.NOT_FINISHED
    assert run.outcome.time_s <= 100.0 + 1e-6


def test_a_policy_can_send_the_vehicle_home(default_scenario: Scenario) -> None:
    """A policy that orders RTL when the fault appears lands the vehicle at base."""
    seen: list[str] = []

    def policy(vehicle: SimVehicle, events: Sequence[Event]) -> None:
        if any(e.kind == "fault" for e in events):
            seen.append("fault")
            vehicle.set_mode(FlightMode.RTL)

    run = run_headless(default_scenario, seed=0, policy=policy)
    assert seen == ["fault"]
    assert run.outcome.result is Result.LANDED_AT_BASE
    assert run.outcome.waypoints == default_scenario.waypoint_ids[:3]
