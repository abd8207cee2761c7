"""The onboard agent, in process: noisy telemetry from the simulated vehicle into the health
monitor, and the decision policy on the monitor's 10 s cadence.

The agent sees what the link would give it (cell voltages, the sensed current and its count,
position, ground velocity, airspeed, mode, current seq), never the pack's truth.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from missions.scenario import Scenario
from mavlink_sim import SimVehicle
from mavlink_sim.vehicle.nav_items import NavItem, Step
from onboard.config import AgentConfig
from onboard.estimators.auxiliary import AuxiliaryEstimator, MissionItemPlan
from onboard.estimators.cell_model import NEW_CELL
from onboard.faults import DetectedFault
from onboard.monitor import Assessment, HealthMonitor
from onboard.policy import Decision, PolicyState, decide
from onboard.telemetry import Home, TelemetrySample


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorNoise:
    """One standard deviation per reading (the onboard benchmark's values)."""

    cell_v: float = 0.010
    current_a: float = 0.20
    velocity_m_s: float = 0.10
    airspeed_m_s: float = 0.20
    position_m: float = 0.5


def item_plans(vehicle: SimVehicle) -> tuple[MissionItemPlan, ...]:
    """One plan per stored item, seq for seq, so MISSION_CURRENT indexes both alike."""
    home = vehicle.world.home_enu_m
    prev = vehicle.position_enu_m
    plans = []
    for item in vehicle.items:
        prev = _item_position(item, prev, ground_up_m=home[2])
        plans.append(MissionItemPlan(position_enu_m=prev, dwell_s=item.hold_s,
                                     lands=item.step is Step.LAND))
    return tuple(plans)


def _item_position(item: NavItem, prev: tuple[float, float, float], *,
                   ground_up_m: float) -> tuple[float, float, float]:
    e, n = (item.east_m, item.north_m) if item.has_position else prev[:2]
    up = item.up_m if math.isfinite(item.up_m) else prev[2]
    if item.step is Step.LAND:
        up = ground_up_m
    return (float(e), float(n), float(up))


class Agent:
    def __init__(self, scenario: Scenario, vehicle: SimVehicle, *, seed: int,
                 noise: SensorNoise | None = None) -> None:
        config = AgentConfig.from_scenario(scenario)
        spec = scenario.vehicle.battery
        self.config = config.policy
        self.state = PolicyState()
        self.detections: list[DetectedFault] = []
        self._params = scenario.vehicle.planner_params
        self._noise = noise or SensorNoise()
        self._rng = np.random.default_rng([seed, 2])
        self._home = vehicle.world.home_enu_m
        o = scenario.environment.origin
        # Sample positions are ENU about the scenario's origin: the geodetic frame of requests.
        self._origin = Home(lat_deg=o.lat_deg, lon_deg=o.lon_deg, alt_amsl_m=o.alt_amsl_m)
        cell = dataclasses.replace(NEW_CELL, capacity_ah=spec.cell_capacity_ah,
                                   cutoff_v=spec.cell_cutoff_v)
        self.monitor = HealthMonitor(
            series_cells=spec.series_cells, parallel_cells=spec.parallel_cells, cell=cell,
            items=item_plans(vehicle), launch_enu_m=self._home, params=self._params,
            rng=np.random.default_rng([seed, 3]))

    def new_mission(self, vehicle: SimVehicle) -> None:
        """After an upload: cost the new items from where the vehicle hovers.

        Home stays at base (the agent's way-home estimate) and the first leg starts at the
        hover point; from base, the speed-loss detector would take the acceleration out of the
        hover on a base-to-item-0 track for lost speed.
        """
        here = tuple(float(v) for v in vehicle.position_enu_m)
        self.monitor.mission = AuxiliaryEstimator(
            items=item_plans(vehicle), launch_enu_m=self._home, params=self._params,
            resume_seq=0, resume_from_enu_m=here)  # type: ignore[arg-type]

    def observe(self, vehicle: SimVehicle) -> tuple[DetectedFault, ...]:
        new = self.monitor.update(self._sample(vehicle), vehicle.time_s)
        self.detections += new
        return new

    def decide(self, now_s: float) -> Decision:
        return self.decide_on(self.monitor.assess(now_s), now_s)

    def decide_on(self, assessment: Assessment, now_s: float) -> Decision:
        """The policy's step on an assessment already made at ``now_s``."""
        health = assessment.health(home=self._origin)
        decision = decide(self.state, now_s=now_s, config=self.config, health=health)
        self.state = decision.state
        return decision

    def _sample(self, vehicle: SimVehicle) -> TelemetrySample:
        n, rng, pack = self._noise, self._rng, vehicle.pack
        cells = np.asarray(pack.cell_voltages_v) + rng.normal(0.0, n.cell_v,
                                                               len(pack.cell_voltages_v))
        vel = np.asarray(vehicle.kin.velocity_enu_m_s)
        air = math.nan
        if vehicle.airborne:
            we, wn = vehicle.wind_en_m_s()
            air = math.hypot(vel[0] - we, vel[1] - wn) + float(rng.normal(0.0, n.airspeed_m_s))
        pos = np.asarray(vehicle.position_enu_m) + rng.normal(0.0, n.position_m, 3)
        return TelemetrySample(
            time_s=vehicle.time_s, voltage_v=float(cells.sum()), cell_voltages_v=tuple(cells),
            current_a=pack.measured_current_a + float(rng.normal(0.0, n.current_a)),
            consumed_ah=pack.measured_charge_drawn_ah,
            position_enu_m=tuple(pos), velocity_enu_m_s=tuple(vel + rng.normal(
                0.0, n.velocity_m_s, 3)),
            airspeed_m_s=air, mode=vehicle.mode.value.upper(),
            mission_seq=vehicle.current_seq)
