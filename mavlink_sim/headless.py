"""Fly a scenario in process, without sockets, as fast as the CPU allows (campaigns, --start-at).

``policy`` is called every ``policy_period_s`` of vehicle time with the vehicle and the events
since its last call; it may command the vehicle (hold, new mission, set current, RTL...).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from missions.items import Flavour
from missions.scenario import Scenario
from mavlink_sim.plan import original_rows
from mavlink_sim.truth_log import TruthLog
from mavlink_sim.vehicle.model import SimVehicle
from mavlink_sim.vehicle.records import Event, Outcome
from mavlink_sim.vehicle.world import World, world_for

Policy = Callable[[SimVehicle, Sequence[Event]], None]
MAX_FLIGHT_S = 4 * 3600.0


@dataclass(frozen=True, slots=True, kw_only=True)
class HeadlessRun:
    outcome: Outcome
    events: tuple[Event, ...]


def new_vehicle(scenario: Scenario, *, seed: int, flavour: Flavour | str = Flavour.PX4,
                world: World | None = None) -> SimVehicle:
    return SimVehicle(world or world_for(scenario), rng=np.random.default_rng(seed),
                      home_at_seq0=Flavour(flavour) is Flavour.ARDUPILOT)


def autostart(vehicle: SimVehicle, scenario: Scenario, flavour: Flavour | str = Flavour.PX4
              ) -> None:
    """Load the scenario's original mission, arm and start it (the vehicle takes off)."""
    vehicle.replace_mission(original_rows(scenario, flavour))
    vehicle.arm()
    vehicle.start_mission()


def fly(vehicle: SimVehicle, *, until_s: float, dt_s: float = 0.1, policy: Policy | None = None,
        policy_period_s: float = 1.0, stop_when_finished: bool = True,
        log: TruthLog | None = None) -> list[Event]:
    """Step ``vehicle`` to vehicle time ``until_s`` (or its landing or failure)."""
    events: list[Event] = []
    pending: list[Event] = []
    next_policy = vehicle.time_s
    while vehicle.time_s < until_s - 1e-9:
        vehicle.step(min(dt_s, until_s - vehicle.time_s))
        new = vehicle.drain_events()
        events += new
        pending += new
        if log is not None:
            log.observe(vehicle, new)
        if policy is not None and vehicle.time_s >= next_policy:
            policy(vehicle, tuple(pending))
            pending = []
            next_policy += policy_period_s
        if stop_when_finished and vehicle.ended:
            break
    return events


def run_headless(scenario: Scenario, *, seed: int = 0, flavour: Flavour | str = Flavour.PX4,
                 world: World | None = None, policy: Policy | None = None,
                 until_s: float = MAX_FLIGHT_S, dt_s: float = 0.1,
                 policy_period_s: float = 1.0, log: TruthLog | None = None) -> HeadlessRun:
    """Autostart the scenario's mission and fly it to its end (or ``until_s``)."""
    vehicle = new_vehicle(scenario, seed=seed, flavour=flavour, world=world)
    autostart(vehicle, scenario, flavour)
    events = vehicle.drain_events()
    events += fly(vehicle, until_s=until_s, dt_s=dt_s, policy=policy,
                  policy_period_s=policy_period_s, log=log)
    if log is not None:
        log.write_outcome(vehicle.outcome())
    return HeadlessRun(outcome=vehicle.outcome(), events=tuple(events))
