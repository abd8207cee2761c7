"""The agent's health monitor: every estimator and the fault detector wired together (pure).

``update(sample, now_s)`` runs per telemetry sample (battery filter, wind, fault detection, and
the estimators' reconfiguration once a fault is isolated); ``assess(now_s)`` runs on the 10 s
vehicle-time cadence and costs the rest of the mission against the battery's end of discharge.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from missions.performance import FlightCondition, PerformanceParams
from missions.scenario import FaultType
from onboard.estimators.auxiliary import (
    AuxiliaryEstimator, LegBudget, MissionItemPlan, RemainingMission,
)
from onboard.estimators.battery import BatteryEstimate, BatteryEstimator, BatteryFilterParams
from onboard.estimators.cell_model import CellModel
from onboard.estimators.power import modelled_current_a
from onboard.estimators.rul import EodPrediction, power_deadline_s, predict_eod
from onboard.estimators.wind import WindEstimate, WindEstimator
from onboard.faults import DetectedFault, DetectorParams, FaultDetector
from onboard.policy import FaultReport, Health
from onboard.telemetry import Home, TelemetrySample

# The battery filter's band is mostly its prior (a new pack's capacity +- 12 %) until it has seen
# a few minutes of load: a shortfall is not called on it before then (faults still are).
BATTERY_SETTLE_S = 180.0
# The end-of-discharge band's draws: the same standard normals at every assessment (common random
# numbers), so the band moves with the estimate, not with the sampling; the 5th percentile of a
# few dozen fresh draws jumped by +-5 % between assessments and called shortfalls on that alone.
EOD_DRAWS = 64
# Evidence that ends the wait between the two readings of an unsensed draw (draw or charge
# step): a likelihood ratio of e^EVIDENCE_NATS over the samples since.
EVIDENCE_NATS = 20.0
# What the pack must still deliver near the end of a plan: the remaining profile's hungriest
# sustained piece (10 s or more: not a turn or a climb's first seconds), for as long as that piece
# lasts, at POWER_RESERVE_FRAC more power than modelled (the model is a few per cent off the
# airframe: 278 W modelled against about 300 W flown upwind in campaign seed 691, where the last
# leg pulled a cell that had lost its series neighbour to cut-off at half charge).
POWER_RESERVE_FRAC = 0.05
SUSTAINED_S = 10.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Assessment:
    """What the policy decides on: the battery's end of discharge against the mission's need."""

    time_s: float
    battery: EodPrediction
    mission: RemainingMission
    wind: WindEstimate
    faults: tuple[DetectedFault, ...]
    speed_factor: float
    parasitic_power_w: float
    power_scale: float
    position_enu_m: tuple[float, float, float]
    cruise_speed_m_s: float
    battery_age_s: float = math.inf  # how long the battery filter has been running
    # After this long the pack can no longer deliver the mission's hungriest sustained piece (plus
    # the reserve): a mission, or a plan the GCS is asked for, must be over by then.
    power_deadline_s: float = math.inf

    def health(self, *, home: Home) -> Health:
        """The policy's view of this assessment; ``home`` is the origin of its positions."""
        b, m = self.battery, self.mission
        return Health(
            time_s=self.time_s, position_enu_m=self.position_enu_m, home=home,
            next_seq=m.next_seq,
            battery_time_s=b.time_left_s, battery_time_std_s=b.time_left_std_s,
            battery_time_low_s=min(b.time_left_p05_s, b.time_left_s),
            power_deadline_s=self.power_deadline_s,
            battery_energy_wh=b.energy_left_wh, battery_energy_std_wh=b.energy_left_std_wh,
            need_time_s=m.flight_time_s, need_energy_wh=m.energy_wh,
            home_time_s=m.home_time_s, home_energy_wh=m.home_energy_wh,
            ground_speed_m_s=self.cruise_speed_m_s * self.speed_factor,
            wind_east_m_s=self.wind.east_m_s, wind_north_m_s=self.wind.north_m_s,
            speed_factor=self.speed_factor, parasitic_power_w=self.parasitic_power_w,
            battery_settled=self.battery_age_s >= BATTERY_SETTLE_S,
            faults=tuple(FaultReport(type=f.type, magnitude=f.magnitude, key=fault_key(f))
                         for f in self.faults),
        )


def fault_key(fault: DetectedFault) -> str:
    """One key per physical fault, whatever its onset estimate."""
    return f"{fault.type.value}:{fault.arrangement}:{fault.group}:{fault.sensed}"


class HealthMonitor:
    def __init__(self, *, series_cells: int, parallel_cells: int, cell: CellModel,
                 items: tuple[MissionItemPlan, ...], launch_enu_m: tuple[float, float, float],
                 params: PerformanceParams, rng: np.random.Generator,
                 budgets: tuple[LegBudget, ...] | None = None,
                 filter_params: BatteryFilterParams | None = None,
                 detector_params: DetectorParams | None = None) -> None:
        self._params = params
        self._rng = rng
        self._eod_seed = int(rng.integers(1 << 31))
        self.battery = BatteryEstimator(series_cells=series_cells, parallel_cells=parallel_cells,
                                        cell=cell, params=filter_params)
        self.wind = WindEstimator()
        self.mission = AuxiliaryEstimator(items=items, launch_enu_m=launch_enu_m,
                                          params=params, budgets=budgets)
        self.detector = FaultDetector(series_cells=series_cells, params=params,
                                      detector=detector_params)
        self._sample: TelemetrySample | None = None
        self._burst_deadline_at_s = math.inf  # the last power deadline, in vehicle time
        self._speed_factor = 1.0
        self._parasitic_a = 0.0
        self._sensed = True
        # After an unsensed draw is isolated: the same samples read as a charge step instead
        # (at its onset the two look alike: every group's voltage drops, the current does not
        # change). Until the voltages that follow favour one reading by EVIDENCE_NATS, the time
        # left is the shorter of the two; then the other is dropped.
        self._charge_step: BatteryEstimator | None = None
        self._evidence = 0.0  # log-likelihood of the draw reading minus the charge step's

    def update(self, sample: TelemetrySample, now_s: float) -> tuple[DetectedFault, ...]:
        """Per sample; returns the faults isolated by this sample. A sample whose current the
        autopilot did not measure gets the performance model's current for its flight condition
        (so the sensed-load test sees no excess: only the voltage can show a fault then)."""
        wind = self.wind.update(sample, now_s)
        if not sample.current_sensed:
            amps = modelled_current_a(sample, self._params, (wind.east_m_s, wind.north_m_s))
            sample = dataclasses.replace(sample, current_a=amps)
        battery = self.battery.update(sample, now_s)
        if self._charge_step is not None:
            step = self._charge_step.update(sample, now_s)
            self._evidence += _log_likelihood(battery) - _log_likelihood(step)
            if abs(self._evidence) >= EVIDENCE_NATS:
                if self._evidence < 0.0:  # the charge step explains the voltages better
                    self.battery, battery = self._charge_step, step
                self._charge_step = None
        cruising, track = self.mission.cruise_state(sample, now_s)
        new = self.detector.update(
            sample, now_s, battery=battery,
            cruise_speed_m_s=self._params.cruise_speed_m_s if cruising else None,
            track_en=track, wind_en_m_s=(wind.east_m_s, wind.north_m_s))
        for fault in new:
            self._reconfigure(fault)
        self._sample = sample
        return new

    def assess(self, now_s: float) -> Assessment:
        if self._sample is None or self.battery.estimate is None:
            raise RuntimeError("assess() needs at least one update() first")
        wind = self.wind.estimate
        volts = self._sample.voltage_v
        extra_w = self._parasitic_a * volts if self._sensed else 0.0
        condition = FlightCondition(wind_east_m_s=wind.east_m_s, wind_north_m_s=wind.north_m_s,
                                    speed_factor=self._speed_factor, extra_power_w=extra_w)
        scale = self.detector.power_bias
        mission = self.mission.update(self._sample, now_s, condition=condition, power_scale=scale)
        pack = self.battery.estimate
        eod = predict_eod(pack, mission.profile, rng=np.random.default_rng(self._eod_seed),
                          draws=EOD_DRAWS)
        if self._charge_step is not None and self._charge_step.estimate is not None:
            step_eod = predict_eod(self._charge_step.estimate, mission.profile,
                                   rng=np.random.default_rng(self._eod_seed), draws=EOD_DRAWS)
            if step_eod.time_left_s < eod.time_left_s:
                pack, eod = self._charge_step.estimate, step_eod
        amps = self._parasitic_a if self._sensed else self.battery.estimate.extra_current_a
        profile = mission.profile
        pieces = [(w, d) for w, d in zip(profile.power_w, profile.durations_s) if d >= SUSTAINED_S]
        peak_w, peak_s = max(pieces, default=(profile.tail_power_w, SUSTAINED_S))
        base_w = (mission.energy_wh * 3600.0 / mission.flight_time_s
                  if mission.flight_time_s > 0 else profile.tail_power_w)
        # The deadline is when the piece must start; the plan may run on for the piece itself.
        burst_in_s = power_deadline_s(
            pack, base_power_w=base_w,
            burst_power_w=peak_w * (1.0 + POWER_RESERVE_FRAC), burst_s=peak_s,
            horizon_s=eod.time_left_s, guess_s=self._burst_deadline_at_s - now_s)
        self._burst_deadline_at_s = now_s + burst_in_s
        deadline = peak_s + burst_in_s
        return Assessment(time_s=now_s, battery=eod, mission=mission, wind=wind,
                          faults=self.detector.faults, speed_factor=self._speed_factor,
                          # An estimated draw below zero is the filter's noise, not a
                          # load that powers the vehicle: what a request may carry is >= 0.
                          parasitic_power_w=max(amps * volts, 0.0), power_scale=scale,
                          position_enu_m=self._sample.position_enu_m,
                          cruise_speed_m_s=self._params.cruise_speed_m_s,
                          battery_age_s=pack.age_s,
                          power_deadline_s=deadline)

    def _reconfigure(self, fault: DetectedFault) -> None:
        filters = [self.battery, *([self._charge_step] if self._charge_step else [])]
        if fault.type is FaultType.CELL_LOSS and fault.arrangement == "series":
            for each in filters:
                each.apply_series_loss(fault.group, onset_s=fault.onset_s)
        elif fault.type is FaultType.CELL_LOSS:
            for each in filters:
                each.apply_parallel_loss(fault.group, int(fault.magnitude), onset_s=fault.onset_s)
        elif fault.type is FaultType.PARASITIC_LOAD:
            self._parasitic_a, self._sensed = fault.magnitude, fault.sensed
            if not fault.sensed:
                self._charge_step, self._evidence = self.battery.fork(), 0.0
                self._charge_step.apply_charge_step(onset_s=fault.onset_s)
                self.battery.apply_unsensed_draw(fault.magnitude, onset_s=fault.onset_s)
        elif fault.type is FaultType.SPEED_LOSS:
            self._speed_factor = min(max(1.0 - fault.magnitude, 0.05), 1.0)
        if not math.isfinite(self._parasitic_a):
            self._parasitic_a = 0.0


def _log_likelihood(estimate: BatteryEstimate) -> float:
    """How likely this sample's group voltages were under the filter's prediction."""
    innov, std = estimate.innovation_v, estimate.innovation_std_v
    act = np.array(estimate.active) & (std > 0.0)
    z = innov[act] / std[act]
    return float(-0.5 * np.sum(z * z) - np.sum(np.log(std[act])))
