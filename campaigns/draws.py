"""Random flights like the paper's experiments, each one reproducible from its seed alone.

A draw: a UAV of 40-80 past flights on one of the environment's loops (19-22 min) in either
direction, a fault at 50-400 s of flight (series or parallel cell loss; a 2-10 A parasitic load
the current sensor sees or not; a 10-40 % speed loss) and a 1.5-3.5 N wind from anywhere.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from missions.environment import Environment
from missions.loader import load_scenario
from missions.scenario import Fault, FaultType, Scenario, Wind

BASE_SCENARIO = "default"
DIRECTIONS = ("counter_clockwise", "clockwise")
FAULT_KINDS = ("cell_loss_series", "cell_loss_parallel", "parasitic_sensed",
               "parasitic_unsensed", "speed_loss")


@dataclass(frozen=True, slots=True, kw_only=True)
class Draw:
    seed: int
    trajectory: str
    direction: str
    past_flights: int
    wind_force_n: float
    wind_from_deg: float
    fault_type: FaultType
    fault_onset_s: float
    fault_magnitude: float
    fault_arrangement: str = "series"
    fault_sensed: bool = True

    @property
    def fault_kind(self) -> str:
        """The fault type with its variant: the rows of the per-fault summaries."""
        if self.fault_type is FaultType.CELL_LOSS:
            return f"cell_loss_{self.fault_arrangement}"
        if self.fault_type is FaultType.PARASITIC_LOAD:
            return "parasitic_sensed" if self.fault_sensed else "parasitic_unsensed"
        return "speed_loss"

    def fault(self) -> Fault:
        return Fault(type=self.fault_type, onset_s=self.fault_onset_s,
                     magnitude=self.fault_magnitude, arrangement=self.fault_arrangement,
                     sensed=self.fault_sensed)


def draw(seed: int, *, trajectories: tuple[str, ...] = ()) -> Draw:
    """The flight of ``seed``; ``trajectories`` defaults to every loop of the base environment."""
    rng = np.random.default_rng([seed, 0xD2A])
    names = trajectories or tuple(sorted(base_scenario().environment.trajectories))
    trajectory = names[int(rng.integers(len(names)))]
    direction = DIRECTIONS[int(rng.integers(2))]
    past = int(rng.integers(40, 81))
    force = float(rng.uniform(1.5, 3.5))
    from_deg = float(rng.uniform(0.0, 360.0))
    kind = list(FaultType)[int(rng.integers(len(FaultType)))]
    onset = float(rng.uniform(50.0, 400.0))
    arrangement, sensed = "series", True
    if kind is FaultType.CELL_LOSS:
        arrangement, magnitude = ("series", "parallel")[int(rng.integers(2))], 1.0
    elif kind is FaultType.PARASITIC_LOAD:
        magnitude, sensed = float(rng.uniform(2.0, 10.0)), bool(rng.integers(2))
    else:
        magnitude = float(rng.uniform(0.10, 0.40))
    return Draw(seed=seed, trajectory=trajectory, direction=direction, past_flights=past,
                wind_force_n=force, wind_from_deg=from_deg, fault_type=kind, fault_onset_s=onset,
                fault_magnitude=magnitude, fault_arrangement=arrangement, fault_sensed=sensed)


@lru_cache(maxsize=4)
def base_scenario(name: str = BASE_SCENARIO) -> Scenario:
    """Loaded once per process: the environment, vehicle and replanning settings every draw shares."""
    return load_scenario(name)


def scenario_for(d: Draw, base: Scenario | None = None) -> Scenario:
    base = base or base_scenario()
    env = base.environment
    ids = tuple(env.trajectories[d.trajectory])
    if _is_ccw(env, ids) != (d.direction == "counter_clockwise"):
        ids = tuple(reversed(ids))
    vehicle = dataclasses.replace(base.vehicle, past_flights=d.past_flights)
    return dataclasses.replace(
        base, name=f"draw-{d.seed}", trajectory_name=d.trajectory, waypoint_ids=ids,
        direction=d.direction, vehicle=vehicle,
        wind=Wind(force_n=d.wind_force_n, from_deg=d.wind_from_deg), fault=d.fault(),
        replan_point=None)


def _is_ccw(env: Environment, ids: tuple[str, ...]) -> bool:
    pts = np.array([[env.waypoint(i).east_m, env.waypoint(i).north_m] for i in ids])
    x, y = pts[:, 0], pts[:, 1]
    return float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)) > 0
