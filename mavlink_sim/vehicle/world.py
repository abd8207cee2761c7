"""Everything fixed for one simulated flight, derived once from a scenario: the world.

The environment and its inflated obstacles, home, the truth performance parameters, the wind,
the fault and the battery pack layout. ``cell_capacity_ah`` scales progpy's 2.16 Ah cell as if
it were that many such cells in parallel (charge and capacitances up, resistances down).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from missions.environment import Environment
from missions.performance import PerformanceParams
from missions.scenario import BatterySpec, Fault, Scenario
from mavlink_sim.battery import PackSpec, PackState, new_pack
from mavlink_sim.battery.cell import CellParams
from mavlink_sim.vehicle.physics import ConvexObstacle
from mavlink_sim.vehicle.wind import WindModel

DEFAULT_GUST_SIGMA_M_S = 0.3


def cell_for(battery: BatterySpec) -> CellParams:
    base = CellParams()
    k = battery.cell_capacity_ah / base.capacity_ah
    return dataclasses.replace(
        base, charge_max_c=base.charge_max_c * k, capacity_c=base.capacity_c * k,
        cb3_f=base.cb3_f * k, cb2_f=base.cb2_f * k, cb1_f=base.cb1_f * k, cb0_f=base.cb0_f * k,
        cs_f=base.cs_f * k, ccp_f=base.ccp_f * k, rs_ohm=base.rs_ohm / k,
        rcp0_ohm=base.rcp0_ohm / k, rcp1_ohm=base.rcp1_ohm / k, rp_ohm=base.rp_ohm / k,
        heat_capacity_j_k=base.heat_capacity_j_k * k, cutoff_v=battery.cell_cutoff_v,
    )


def pack_spec_for(battery: BatterySpec) -> PackSpec:
    return PackSpec(series_cells=battery.series_cells, parallel_cells=battery.parallel_cells,
                    cell=cell_for(battery))


@dataclass(frozen=True, slots=True, kw_only=True)
class World:
    env: Environment
    truth: PerformanceParams
    wind: WindModel
    fault: Fault | None
    battery: BatterySpec
    past_flights: int
    obstacles: tuple[ConvexObstacle, ...]
    home_enu_m: tuple[float, float, float]
    default_dwell_s: float

    @property
    def nominal_capacity_ah(self) -> float:
        """What the autopilot is told the pack holds (new cells): its coulomb count's 100 %."""
        return self.battery.parallel_cells * self.battery.cell_capacity_ah

    @property
    def ground_up_m(self) -> float:
        return self.home_enu_m[2]

    def new_pack(self, rng: np.random.Generator) -> PackState:
        return new_pack(pack_spec_for(self.battery), past_flights=self.past_flights, rng=rng)


def world_for(scenario: Scenario, *, gust_sigma_m_s: float = DEFAULT_GUST_SIGMA_M_S,
              wind_force_n: float | None = None, past_flights: int | None = None,
              fault: Fault | None | bool = True) -> World:
    """The world of ``scenario``; keyword overrides serve campaigns and tests.

    ``fault=True`` keeps the scenario's fault, ``None``/``False`` removes it, a Fault replaces it.
    """
    truth = scenario.vehicle.truth_params
    wind = scenario.wind if wind_force_n is None else dataclasses.replace(
        scenario.wind, force_n=wind_force_n)
    east, north = wind.velocity_en_m_s(truth)
    env = scenario.environment
    chosen = scenario.fault if fault is True else (None if fault is False else fault)
    obstacles = tuple(
        ConvexObstacle.from_polygon(b.id, poly.tolist())
        for b, poly in zip(env.obstacles(), env.inflated_obstacles(), strict=True)
    )
    base = env.base
    flights = scenario.vehicle.past_flights if past_flights is None else past_flights
    if not math.isfinite(gust_sigma_m_s) or gust_sigma_m_s < 0:
        raise ValueError(f"gust_sigma_m_s must be >= 0, got {gust_sigma_m_s!r}")
    return World(
        env=env, truth=truth,
        wind=WindModel(mean_east_m_s=east, mean_north_m_s=north, gust_sigma_m_s=gust_sigma_m_s),
        fault=chosen or None, battery=scenario.vehicle.battery, past_flights=flights,
        obstacles=obstacles, home_enu_m=(base.east_m, base.north_m, base.alt_m),
        default_dwell_s=scenario.replanning.dwell_s,
    )
