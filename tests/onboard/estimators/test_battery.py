"""The battery UKF and the RUL prediction against the simulator's pack (the truth)."""

from __future__ import annotations

import numpy as np
import pytest

from mavlink_sim.battery import PackSpec, new_pack, step
from mavlink_sim.battery.cell import CellParams
from onboard.estimators.battery import CAP, RES, BatteryEstimator
from onboard.estimators.cell_model import ocv_v
from onboard.estimators.rul import PowerProfile, predict_eod
from onboard.telemetry import TelemetrySample


def _power(k: int) -> float:
    return 8.0 if k < 10 else (223.0 if (k // 100) % 2 else 190.0)


@pytest.fixture(scope="module")
def flown() -> tuple[BatteryEstimator, object]:
    rng = np.random.default_rng(3)
    # The shipped scenarios' 2.5 V cut-off, which the agent's new-cell model defaults to.
    pack = new_pack(PackSpec(series_cells=4, parallel_cells=4, cell=CellParams(cutoff_v=2.5)),
                    past_flights=80, rng=rng)
    est = BatteryEstimator(series_cells=4, parallel_cells=4)
    for k in range(900):
        pack = step(pack, power_w=_power(k), dt_s=1.0)
        volts = np.array(pack.cell_voltages_v) + rng.normal(0.0, 0.01, 4)
        est.update(TelemetrySample(
            time_s=pack.time_s, voltage_v=float(volts.sum()), cell_voltages_v=tuple(volts),
            current_a=pack.measured_current_a + float(rng.normal(0.0, 0.2)),
            position_enu_m=(0.0, 0.0, 0.0), velocity_enu_m_s=(0.0, 0.0, 0.0)), pack.time_s)
    return est, pack


def test_ocv_table_matches_a_new_cell_at_rest() -> None:
    """The agent's OCV table reproduces the new cell's rest voltage at full charge."""
    cell = CellParams()
    cb_full = cell.cb3_f + cell.cb2_f + cell.cb1_f + cell.cb0_f
    assert abs(float(ocv_v(1.0)) - cell.charge_max_c / cb_full) < 0.01


def test_filter_learns_aged_capacity_and_resistance(flown) -> None:  # type: ignore[no-untyped-def]
    """From a new pack's parameters, 15 min of flight finds capacity and resistance within 5 %."""
    est, pack = flown
    truth_cap = np.array(pack.bank.capacity_c).reshape(4, 4).mean(axis=1) / 7777.0
    truth_res = np.array(pack.bank.resistance_factor).reshape(4, 4).mean(axis=1)
    assert np.all(np.abs(est.estimate.mean[:, CAP] - truth_cap) < 0.05)
    assert np.all(np.abs(est.estimate.mean[:, RES] / truth_res - 1.0) < 0.05)
    truth_soc = pack.cell_grid("cell_soc").mean(axis=1)
    assert np.all(np.abs(est.estimate.soc - truth_soc) < 0.03)


def test_rul_matches_the_pack_flown_to_cutoff(flown) -> None:  # type: ignore[no-untyped-def]
    """Predicted end of discharge under the same load is within 10 % of the truth."""
    est, pack = flown
    k0 = 900
    profile = PowerProfile(durations_s=(1.0,) * 3000,
                           power_w=tuple(_power(k) for k in range(k0, k0 + 3000)),
                           tail_power_w=200.0)
    pred = predict_eod(est.estimate, profile, rng=np.random.default_rng(0))
    truth, k = pack, k0
    while not truth.at_cutoff:
        truth = step(truth, power_w=_power(k), dt_s=1.0)
        k += 1
    assert abs(pred.time_left_s - (k - k0)) <= 0.1 * (k - k0)
    assert pred.time_left_p05_s <= pred.time_left_s <= pred.time_left_p95_s


def test_a_shorted_group_is_left_out() -> None:
    """After apply_series_loss the group no longer counts towards the pack."""
    est = BatteryEstimator(series_cells=4, parallel_cells=3)
    sample = TelemetrySample(time_s=0.0, voltage_v=16.0, cell_voltages_v=(4.0,) * 4, current_a=0.0,
                             position_enu_m=(0.0, 0.0, 0.0), velocity_enu_m_s=(0.0, 0.0, 0.0))
    est.update(sample, 0.0)
    est.apply_series_loss(2)
    assert est.update(sample, 1.0).active == (True, True, False, True)


def test_power_profile_energy() -> None:
    """Energy over a horizon sums the pieces and the tail."""
    profile = PowerProfile(durations_s=(3600.0,), power_w=(100.0,), tail_power_w=50.0)
    assert profile.energy_wh(7200.0) == pytest.approx(150.0)


def _rested(time_s: float) -> TelemetrySample:
    return TelemetrySample(time_s=time_s, voltage_v=16.0, cell_voltages_v=(4.0,) * 4,
                           current_a=0.0, position_enu_m=(0.0, 0.0, 0.0),
                           velocity_enu_m_s=(0.0, 0.0, 0.0))


def test_series_loss_shows_in_the_estimate_at_once() -> None:
    """The estimate read right after apply_series_loss (before any new sample) leaves it out."""
    est = BatteryEstimator(series_cells=4, parallel_cells=3)
    for k in range(5):
        est.update(_rested(float(k)), float(k))
    est.apply_series_loss(2, onset_s=2.5)
    assert est.estimate is not None
    assert est.estimate.active == (True, True, False, True)


def test_estimate_age_counts_from_the_first_sample() -> None:
    """age_s is the vehicle time since the filter's first sample."""
    est = BatteryEstimator(series_cells=4, parallel_cells=3)
    est.update(_rested(100.0), 100.0)
    assert est.update(_rested(130.0), 130.0).age_s == pytest.approx(30.0)


def test_ocv_table_reaches_the_floor() -> None:
    """Fitted down to the 2.5 V floor: rising over the whole table, near 2.5 V at its bottom."""
    soc = np.linspace(-0.002, 1.0, 2001)
    assert np.all(np.diff(ocv_v(soc)) > 0.0)
    assert 2.5 <= float(ocv_v(-0.002)) < 2.7


def test_fast_load_changes_do_not_bias_the_learned_capacity() -> None:
    """Power that changes every half second (gusts) leaves capacity and resistance within 3 %."""
    rng = np.random.default_rng(5)
    pack = new_pack(PackSpec(series_cells=4, parallel_cells=4, cell=CellParams(cutoff_v=2.5)),
                    past_flights=60, rng=rng)
    est = BatteryEstimator(series_cells=4, parallel_cells=4)
    for k in range(1800):
        power = 8.0 if k < 20 else _power(k // 2) * (1.0 + 0.1 * float(rng.standard_normal()))
        pack = step(pack, power_w=power, dt_s=0.5)
        volts = np.array(pack.cell_voltages_v) + rng.normal(0.0, 0.01, 4)
        est.update(TelemetrySample(
            time_s=pack.time_s, voltage_v=float(volts.sum()), cell_voltages_v=tuple(volts),
            current_a=pack.measured_current_a + float(rng.normal(0.0, 0.2)),
            position_enu_m=(0.0, 0.0, 0.0), velocity_enu_m_s=(0.0, 0.0, 0.0)), pack.time_s)
    truth_cap = np.array(pack.bank.capacity_c).reshape(4, 4).mean(axis=1) / 7777.0
    truth_res = np.array(pack.bank.resistance_factor).reshape(4, 4).mean(axis=1)
    assert abs(float(np.mean(est.estimate.mean[:, CAP] / truth_cap)) - 1.0) < 0.03
    assert abs(float(np.mean(est.estimate.mean[:, RES] / truth_res)) - 1.0) < 0.03
