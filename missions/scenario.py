"""The scenario schema: environment, vehicle, trajectory, wind, fault and replanning settings.

One schema, owned here, read by the planner, the simulator, the agent and the campaigns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

from missions.environment import Environment
from missions.performance import FlightCondition, PerformanceParams, wind_speed_from_force
from missions.resources import Resources


class FaultType(StrEnum):
    CELL_LOSS = "cell_loss"
    PARASITIC_LOAD = "parasitic_load"
    SPEED_LOSS = "speed_loss"


@dataclass(frozen=True, slots=True, kw_only=True)
class Fault:
    """An injected fault. Magnitude: cells lost (cell_loss), amperes (parasitic_load), or the
    fraction of speed lost (speed_loss, 0.1-0.4)."""

    type: FaultType
    onset_s: float
    magnitude: float
    arrangement: str = "series"  # cell_loss: which cell is lost, one of S series or one of P
    sensed: bool = True  # parasitic_load: whether the current sensor sees the extra draw


@dataclass(frozen=True, slots=True, kw_only=True)
class Wind:
    """Steady wind as the paper draws it: a force on the airframe and the direction it blows
    *from* (degrees clockwise from north, meteorological convention)."""

    force_n: float
    from_deg: float

    def velocity_en_m_s(self, params: PerformanceParams) -> tuple[float, float]:
        speed = wind_speed_from_force(self.force_n, params)
        toward = math.radians(self.from_deg + 180.0)
        return speed * math.sin(toward), speed * math.cos(toward)

    def condition(self, params: PerformanceParams) -> FlightCondition:
        east, north = self.velocity_en_m_s(params)
        return FlightCondition(wind_east_m_s=east, wind_north_m_s=north)


# The cells' datasheet discharge floor: the shipped scenarios fly to it and the onboard agent's
# cell model is characterised down to it.
DEFAULT_CELL_CUTOFF_V = 2.5


@dataclass(frozen=True, slots=True, kw_only=True)
class BatterySpec:
    series_cells: int
    parallel_cells: int
    cell_capacity_ah: float
    cell_cutoff_v: float = DEFAULT_CELL_CUTOFF_V


# The shipped scenarios' pack, 4S4P of 2.2 Ah cells: the onboard agent's default when it is
# given no scenario (a scenario's own pack always wins).
DEFAULT_BATTERY = BatterySpec(series_cells=4, parallel_cells=4, cell_capacity_ah=2.2)


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleSpec:
    past_flights: int
    battery: BatterySpec
    planner_params: PerformanceParams
    truth_params: PerformanceParams


@dataclass(frozen=True, slots=True, kw_only=True)
class ReplanSettings:
    reward_original: float = 5.0
    reward_alternate: float = 1.0
    cutoff_m: float = 60.0
    # Most originals a replan may keep, as "remaining minus k" (the paper: remaining - 1), or None.
    keep_originals_minus: int | None = 1
    dwell_s: float = 90.0
    agent_margin_frac: float = 0.05
    gcs_margin_frac: float = 0.08
    round_trip_s: float = 2.0
    deadline_s: float = 1.5
    max_replans: int = 2


@dataclass(frozen=True, slots=True, kw_only=True)
class ReplanPoint:
    """For one-shot planning: where the vehicle hovers and what it has left."""

    east_m: float
    north_m: float
    alt_m: float
    next_index: int  # index in the trajectory of the next original not yet reached
    elapsed_s: float
    limits: Resources


@dataclass(frozen=True, slots=True, kw_only=True)
class Scenario:
    name: str
    source: str
    description: str
    environment: Environment
    vehicle: VehicleSpec
    trajectory_name: str
    waypoint_ids: tuple[str, ...]  # in flying order (direction applied)
    direction: str
    wind: Wind
    fault: Fault | None
    replanning: ReplanSettings
    replan_point: ReplanPoint | None
    extra: dict[str, object] = field(default_factory=dict, compare=False)

    def max_originals(self, remaining: int) -> int | None:
        k = self.replanning.keep_originals_minus
        return None if k is None else max(remaining - k, 0)
