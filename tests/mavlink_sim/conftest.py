"""Fixtures for the simulator tests: vehicles in the default scenario's world, cached flights."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from missions.scenario import Scenario
from mavlink_sim.headless import HeadlessRun, run_headless
from mavlink_sim.vehicle.model import SimVehicle
from mavlink_sim.vehicle.world import World, world_for

VehicleFactory = Callable[..., SimVehicle]


@pytest.fixture
def calm_world(default_scenario: Scenario) -> World:
    """The default world without gusts or fault: flights are exactly repeatable."""
    return world_for(default_scenario, gust_sigma_m_s=0.0, fault=False)


@pytest.fixture
def make_vehicle(default_scenario: Scenario) -> VehicleFactory:
    def make(*, seed: int = 1, home_at_seq0: bool = False, **world_kwargs: object) -> SimVehicle:
        world_kwargs.setdefault("gust_sigma_m_s", 0.0)
        world_kwargs.setdefault("fault", False)
        world = world_for(default_scenario, **world_kwargs)  # type: ignore[arg-type]
        return SimVehicle(world, rng=np.random.default_rng(seed), home_at_seq0=home_at_seq0)
    return make


def airborne_at(vehicle: SimVehicle, alt_m: float = 30.0) -> SimVehicle:
    """Arm, take off to ``alt_m`` and settle in HOLD."""
    assert vehicle.arm().value == "accepted"
    assert vehicle.takeoff(alt_m).value == "accepted"
    for _ in range(2000):
        vehicle.step(0.1)
        if vehicle.mode.value == "hold":
            break
    vehicle.drain_events()
    return vehicle


@pytest.fixture(scope="session")
def default_fault_flight(default_scenario: Scenario) -> HeadlessRun:
    """The default scenario flown as is (fault, no replanning), seed 0."""
    return run_headless(default_scenario, seed=0)
