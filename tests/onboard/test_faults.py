"""Fault detection and isolation on flights of the default mission (bench driver, sim battery),
and the speed-loss detector on legs flown with the simulator's kinematics."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from bench.bench_onboard import FlightRecord
from mavlink_sim.vehicle.physics import Kinematics, Limits, move_toward, turn_speed_m_s
from missions.performance import PLANNER_ESTIMATE, level_power_w
from missions.scenario import FaultType
from onboard.estimators.auxiliary import AuxiliaryEstimator, MissionItemPlan
from onboard.estimators.battery import BatteryEstimate
from onboard.estimators.cell_model import NEW_CELL
from onboard.faults import DetectedFault, DetectorParams, FaultDetector, SpeedLossDetector
from onboard.telemetry import TelemetrySample
from tests.onboard.conftest import FAULTS

Point = tuple[float, float, float]
CRUISE_M_S = PLANNER_ESTIMATE.cruise_speed_m_s


@pytest.mark.parametrize("name", list(FAULTS))
def test_each_fault_is_isolated_within_30_s(name: str,
                                            faulty_flights: dict[str, FlightRecord]) -> None:
    """The first fault reported is the injected type, within 30 s of vehicle time of onset."""
    record, fault = faulty_flights[name], FAULTS[name]
    assert record.detections, f"{name}: nothing detected"
    first = record.detections[0]
    assert first.type is fault.type
    assert 0.0 <= first.detected_s - fault.onset_s <= 30.0
    assert abs(first.onset_s - fault.onset_s) <= 15.0


@pytest.mark.parametrize("name", list(FAULTS))
def test_only_the_injected_fault_is_reported(name: str,
                                             faulty_flights: dict[str, FlightRecord]) -> None:
    """No second, different fault fires in the minute after the onset (isolation)."""
    assert len(faulty_flights[name].detections) == 1


def test_cell_loss_arrangement_and_group_are_isolated(
        faulty_flights: dict[str, FlightRecord]) -> None:
    """Series and parallel losses are told apart and pinned on the right group."""
    series = faulty_flights["series_cell_loss"].detections[0]
    parallel = faulty_flights["parallel_cell_loss"].detections[0]
    assert (series.arrangement, series.group, series.magnitude) == ("series", 1, 1.0)
    assert (parallel.arrangement, parallel.group, parallel.magnitude) == ("parallel", 2, 1.0)


@pytest.mark.parametrize("name,tolerance", [("sensed_parasitic", 0.15),
                                            ("unsensed_parasitic", 0.35), ("speed_loss", 0.15)])
def test_magnitude_estimates(name: str, tolerance: float,
                             faulty_flights: dict[str, FlightRecord]) -> None:
    """Amperes of a parasitic draw (sensed or not) and the fraction of speed lost."""
    got = faulty_flights[name].detections[0].magnitude
    want = FAULTS[name].magnitude
    assert abs(got - want) <= tolerance * want


def test_parasitic_sensing_is_isolated(faulty_flights: dict[str, FlightRecord]) -> None:
    """A draw the current sensor sees is told from one upstream of it."""
    assert faulty_flights["sensed_parasitic"].detections[0].sensed
    assert not faulty_flights["unsensed_parasitic"].detections[0].sensed


def test_no_false_alarm_on_fault_free_flights(fault_free_flights: list[FlightRecord]) -> None:
    """80 past flights, 3.5 N wind, sensor noise: no fault flag and no policy trigger."""
    for record in fault_free_flights:
        assert record.detections == []
        assert record.triggers == []
        assert record.mission_end_s > 1000.0


# --- speed loss on legs flown with the simulator's kinematics ---------------------------------
@dataclass(frozen=True, slots=True, kw_only=True)
class LegsFlight:
    """What the speed-loss detector made of one flight over ``points``."""

    faults: tuple[DetectedFault, ...]
    cruising_samples: int  # samples the cruise gate let through (0 would make a test vacuous)
    end_s: float


def _fly_legs(points: list[Point], *, dwell_s: float, seed: int, loss: float = 0.0,
              loss_at_s: float = math.inf, sample_period_s: float = 1.0,
              velocity_noise_m_s: float = 0.10) -> LegsFlight:
    """Fly from points[0] through the rest as mavlink_sim does (accelerate, brake into bends
    and dwells), sampling velocity with noise, gated by the auxiliary model's cruise state."""
    rng = np.random.default_rng(seed)
    start, targets = points[0], points[1:]
    items = tuple(MissionItemPlan(position_enu_m=p, dwell_s=dwell_s) for p in targets)
    aux = AuxiliaryEstimator(items=items, launch_enu_m=start, params=PLANNER_ESTIMATE)
    detector = SpeedLossDetector(DetectorParams())
    kin = Kinematics(position_enu_m=start)
    dt, t, next_sample, seq, dwell_until = 0.1, 0.0, 0.0, 0, -1.0
    found: list[DetectedFault] = []
    gated = 0
    while seq < len(targets):
        factor = 1.0 - loss if t >= loss_at_s else 1.0
        limits = Limits(speed_m_s=CRUISE_M_S * factor, climb_m_s=2.0, descent_m_s=1.5)
        if dwell_until >= 0.0:
            kin = Kinematics(position_enu_m=kin.position_enu_m)
            if t >= dwell_until:
                seq, dwell_until = seq + 1, -1.0
        else:
            after = targets[seq + 1] if seq + 1 < len(targets) else None
            exit_v = 0.0 if dwell_s > 0 or after is None else turn_speed_m_s(
                limits.speed_m_s, kin.position_enu_m, targets[seq], after)
            kin, arrived = move_toward(kin, targets[seq], limits, exit_speed_m_s=exit_v, dt_s=dt)
            if arrived:
                if dwell_s > 0:
                    dwell_until = t + dwell_s
                else:
                    seq += 1
        t = round(t + dt, 6)
        if t >= next_sample and seq < len(targets):
            next_sample += sample_period_s
            vel = tuple(np.asarray(kin.velocity_enu_m_s) + rng.normal(0.0, velocity_noise_m_s, 3))
            sample = TelemetrySample(time_s=t, voltage_v=15.0, cell_voltages_v=(3.75,) * 4,
                                     current_a=15.0, position_enu_m=kin.position_enu_m,
                                     velocity_enu_m_s=vel, mode="MISSION", mission_seq=seq)
            cruising, track = aux.cruise_state(sample, t)
            gated += cruising
            fault = detector.update(t, sample.velocity_enu_m_s,
                                    cruise_speed_m_s=CRUISE_M_S if cruising else None,
                                    track_en=track)
            if fault is not None:
                found.append(fault)
    return LegsFlight(faults=tuple(found), cruising_samples=gated, end_s=t)


def _zigzag(lengths_m: list[float], *, turn_deg: float, up_m: float = 30.0) -> list[Point]:
    """A start point and one point per leg, each leg turning ``turn_deg`` from the last."""
    pts, heading, here = [(0.0, 0.0, up_m)], 0.0, np.zeros(2)
    for k, length in enumerate(lengths_m):
        heading += math.radians(turn_deg) * (1 if k % 2 else -1)
        here = here + length * np.array([math.cos(heading), math.sin(heading)])
        pts.append((float(here[0]), float(here[1]), up_m))
    return pts


SHORT_LEGS_M = [11.0, 14.0, 17.0, 12.0, 22.0, 13.0, 16.0, 25.0, 12.0, 19.0, 15.0, 21.0] * 3


@pytest.mark.parametrize("seed", range(4))
def test_short_legs_with_dwells_raise_no_speed_loss(seed: int) -> None:
    """Legs of 11-25 m from a standstill (a dwell at every waypoint, as after a replan): the
    accelerating and braking samples the gate lets through are not counted as lost speed."""
    flight = _fly_legs(_zigzag(SHORT_LEGS_M, turn_deg=70.0), dwell_s=5.0, seed=seed)
    assert flight.cruising_samples >= 20, "the gate let nothing through: the test is vacuous"
    assert flight.faults == ()


@pytest.mark.parametrize("seed", range(4))
def test_short_legs_through_bends_raise_no_speed_loss(seed: int) -> None:
    """Bend points of an obstacle-free path (no dwell): braking into each bend and speeding up
    out of it is not slow flight."""
    flight = _fly_legs(_zigzag(SHORT_LEGS_M, turn_deg=80.0), dwell_s=0.0, seed=seed)
    assert flight.cruising_samples >= 20, "the gate let nothing through: the test is vacuous"
    assert flight.faults == ()


@pytest.mark.parametrize("loss", [0.10, 0.25, 0.40])
def test_a_real_speed_loss_is_detected_within_30_s(loss: float) -> None:
    """A speed loss in the campaigns' range (10-40 %), setting in mid-leg: isolated within 30 s
    of vehicle time."""
    onset_s = 40.0
    flight = _fly_legs(_zigzag([300.0, 300.0, 300.0], turn_deg=60.0), dwell_s=5.0, seed=7,
                       loss=loss, loss_at_s=onset_s)
    assert len(flight.faults) == 1
    fault = flight.faults[0]
    assert fault.type is FaultType.SPEED_LOSS
    assert onset_s <= fault.detected_s <= onset_s + 30.0


@pytest.mark.parametrize("loss", [0.10, 0.25, 0.40])
def test_a_real_speed_loss_magnitude_is_the_fraction_lost(loss: float) -> None:
    """The steady samples measure the fraction lost to within 0.03."""
    flight = _fly_legs(_zigzag([300.0, 300.0], turn_deg=60.0), dwell_s=5.0, seed=11,
                       loss=loss, loss_at_s=30.0)
    assert len(flight.faults) == 1
    assert abs(flight.faults[0].magnitude - loss) <= 0.03


def test_a_speed_loss_on_60_m_legs_with_dwells_is_detected_within_30_s() -> None:
    """Legs long enough to reach cruise between dwells still show a 10 % loss in time."""
    onset_s = 30.0
    flight = _fly_legs(_zigzag([60.0] * 12, turn_deg=70.0), dwell_s=5.0, seed=5, loss=0.10,
                       loss_at_s=onset_s)
    assert len(flight.faults) == 1
    assert onset_s <= flight.faults[0].detected_s <= onset_s + 30.0


def test_an_accelerating_sample_is_not_steady() -> None:
    """2.5 m/s per second (the simulator's acceleration) fails the steadiness test."""
    detector = SpeedLossDetector(DetectorParams())
    for k, speed in enumerate([0.0, 2.5]):
        detector.update(float(k), (speed, 0.0, 0.0), cruise_speed_m_s=None, track_en=(1.0, 0.0))
    assert not detector.steady(2.0, 5.0)


def test_a_held_speed_is_steady() -> None:
    """The same speed a second apart passes the steadiness test."""
    detector = SpeedLossDetector(DetectorParams())
    for k in range(2):
        detector.update(float(k), (4.0, 0.0, 0.0), cruise_speed_m_s=None, track_en=(1.0, 0.0))
    assert detector.steady(2.0, 4.05)


def test_a_sample_after_a_telemetry_gap_is_not_steady() -> None:
    """With nothing in the last three windows, steadiness is unknown: the sample is skipped."""
    detector = SpeedLossDetector(DetectorParams())
    detector.update(0.0, (6.0, 0.0, 0.0), cruise_speed_m_s=None, track_en=(1.0, 0.0))
    assert not detector.steady(10.0, 6.0)


@pytest.mark.parametrize("name", ["speed_steady_window_s", "speed_steady_accel_m_s2"])
def test_steadiness_parameters_must_be_positive(name: str) -> None:
    """A zero window or bound would silently switch the speed-loss detector off."""
    with pytest.raises(ValueError, match=name):
        DetectorParams(**{name: 0.0})


@pytest.mark.parametrize("name", ["parasitic_hold_s", "speed_power_window_s"])
def test_attribution_windows_may_not_be_negative(name: str) -> None:
    """A negative window has no meaning."""
    with pytest.raises(ValueError, match=name):
        DetectorParams(**{name: -1.0})


# --- a speed loss's extra draw against a parasitic load (straight cruise, no wind) -------------
PACK_V = 15.6


def _quiet_battery(time_s: float, current_a: float) -> BatteryEstimate:
    """A filter that explains every voltage (no innovation): only the current and speed speak."""
    groups = 4
    return BatteryEstimate(
        time_s=time_s, active=(True,) * groups, parallel_live=(4,) * groups, cell=NEW_CELL,
        mean=np.ones((groups, 5)), cov=np.zeros((groups, 5, 5)),
        innovation_v=np.zeros(groups), innovation_std_v=np.full(groups, 0.01),
        current_a=current_a)


def _cruise_with_fault(*, loss: float, extra_a: float, onset_s: float = 100.0,
                       end_s: float = 160.0, seed: int = 1) -> tuple[FaultDetector, list[float]]:
    """Straight cruise east at the commanded speed; from ``onset_s`` the speed drops by ``loss``
    and the sensed current rises by ``extra_a``. Returns the detector and the measured/modelled
    power ratio after the onset."""
    rng = np.random.default_rng(seed)
    detector = FaultDetector(series_cells=4, params=PLANNER_ESTIMATE)
    ratios = []
    for k in range(int(end_s) + 1):
        t = float(k)
        faulty = t >= onset_s
        speed = CRUISE_M_S * (1.0 - loss) if faulty else CRUISE_M_S
        model_a = float(level_power_w(speed, PLANNER_ESTIMATE)) / PACK_V
        current = model_a + (extra_a if faulty else 0.0) + float(rng.normal(0.0, 0.2))
        if faulty:
            ratios.append(current / model_a)
        sample = TelemetrySample(
            time_s=t, voltage_v=PACK_V, cell_voltages_v=(PACK_V / 4,) * 4, current_a=current,
            position_enu_m=(speed * t, 0.0, 30.0),
            velocity_enu_m_s=(speed + float(rng.normal(0.0, 0.1)), float(rng.normal(0.0, 0.1)),
                              0.0),
            airspeed_m_s=speed, mode="MISSION", mission_seq=1)
        detector.update(sample, t, battery=_quiet_battery(t, current),
                        cruise_speed_m_s=CRUISE_M_S, track_en=(1.0, 0.0))
    return detector, ratios


def test_a_speed_loss_that_draws_more_current_is_one_speed_loss() -> None:
    """Damaged propulsion: slower and a 2 A heavier draw. The draw is the speed loss's, not a
    parasitic load: one fault, one replan."""
    detector, _ = _cruise_with_fault(loss=0.20, extra_a=2.0)
    assert [f.type for f in detector.faults] == [FaultType.SPEED_LOSS]


def test_a_speed_loss_rebases_the_power_model_on_its_draw() -> None:
    """After the draw is put down to the speed loss, the model's bias is the new ratio."""
    detector, ratios = _cruise_with_fault(loss=0.20, extra_a=2.0)
    assert detector.power_bias == pytest.approx(float(np.mean(ratios)), abs=0.03)


def test_a_parasitic_load_at_full_speed_is_called_at_once() -> None:
    """The same 2 A with the speed held: a sensed parasitic load, within a few samples."""
    detector, _ = _cruise_with_fault(loss=0.0, extra_a=2.0)
    [fault] = detector.faults
    assert fault.type is FaultType.PARASITIC_LOAD and fault.sensed
    assert 100.0 <= fault.detected_s <= 110.0
