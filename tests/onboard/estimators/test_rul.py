"""The end-of-discharge prediction: coarse steps far from cut-off, fine ones near it."""

from __future__ import annotations

import numpy as np

from onboard.estimators.battery import CAP, RES, SOC, V1, BatteryEstimate
from onboard.estimators.cell_model import NEW_CELL
import math

from onboard.estimators.rul import PowerProfile, power_deadline_s, predict_eod


def _estimate(*, soc: float, cap_scale: float = 0.9, res_scale: float = 1.2) -> BatteryEstimate:
    """Four groups of four cells, a little spread between them, a few percent of uncertainty."""
    mean = np.zeros((4, 5))
    mean[:, SOC] = soc + np.array([0.0, 0.01, -0.01, 0.005])
    mean[:, V1] = 0.05
    mean[:, CAP] = cap_scale
    mean[:, RES] = res_scale
    cov = np.tile(np.diag([0.01**2, 0.005**2, 0.02**2, 0.03**2, 1e-8]), (4, 1, 1))
    return BatteryEstimate(time_s=100.0, active=(True,) * 4, parallel_live=(4,) * 4,
                           cell=NEW_CELL, mean=mean, cov=cov, innovation_v=np.zeros(4),
                           innovation_std_v=np.full(4, 0.01), current_a=20.0, started_s=0.0)


def _mission_like(seed: int) -> PowerProfile:
    """Legs at 250-300 W, climbs at 380 W, dwells at 290 W, then hover."""
    rng = np.random.default_rng(seed)
    durations, powers = [], []
    for _ in range(25):
        durations += [float(rng.uniform(2, 8)), float(rng.uniform(10, 60)), 30.0]
        powers += [380.0, float(rng.uniform(250, 300)), 290.0]
    return PowerProfile(durations_s=tuple(durations), power_w=tuple(powers), tail_power_w=290.0)


def test_coarse_steps_agree_with_fine_steps() -> None:
    """60 s steps far from cut-off move the mean draw's end of discharge by under 2 s.

    (A draw that ends within a millivolt at a climb may end at the next climb instead under
    either scheme, so the band's edges are not compared.)
    """
    for seed in range(4):
        est, profile = _estimate(soc=0.9 - 0.1 * seed), _mission_like(seed)
        coarse = predict_eod(est, profile, rng=np.random.default_rng(1), draws=16)
        fine = predict_eod(est, profile, rng=np.random.default_rng(1), draws=16,
                           coarse_step_s=1.0)
        assert coarse.reached_cutoff and fine.reached_cutoff
        assert abs(coarse.time_left_s - fine.time_left_s) < 2.0


def test_a_burst_that_reaches_cutoff_is_not_stepped_over() -> None:
    """A short climb at a sagging pack ends the discharge inside it, as fine steps find."""
    est = _estimate(soc=0.3, res_scale=1.2)
    profile = PowerProfile(durations_s=(45.0, 4.0, 200.0), power_w=(250.0, 400.0, 250.0),
                           tail_power_w=250.0)
    fine = predict_eod(est, profile, rng=np.random.default_rng(1), draws=8, coarse_step_s=1.0)
    coarse = predict_eod(est, profile, rng=np.random.default_rng(1), draws=8)
    assert 45.5 <= fine.time_left_s <= 49.0
    assert abs(coarse.time_left_s - fine.time_left_s) < 0.5


def test_energy_left_is_the_profile_energy_to_the_end() -> None:
    """The energy delivered by the mean draw is the planned energy until its cut-off."""
    profile = _mission_like(7)
    pred = predict_eod(_estimate(soc=0.7), profile, rng=np.random.default_rng(2), draws=8)
    assert abs(pred.energy_left_wh - profile.energy_wh(pred.time_left_s)) < 1e-6


def test_same_seed_same_prediction() -> None:
    """The draws come from the injected generator only."""
    est, profile = _estimate(soc=0.6), _mission_like(3)
    a = predict_eod(est, profile, rng=np.random.default_rng(9), draws=32)
    b = predict_eod(est, profile, rng=np.random.default_rng(9), draws=32)
    assert a == b


def _burst_survives(est: BatteryEstimate, after_s: float, base_w: float, burst_w: float) -> bool:
    profile = PowerProfile(durations_s=(after_s,), power_w=(base_w,), tail_power_w=burst_w)
    eod = predict_eod(est, profile, rng=np.random.default_rng(0), draws=1, coarse_step_s=1.0)
    return eod.time_left_s >= after_s + 30.0


def test_power_deadline_is_the_last_moment_a_burst_can_still_be_delivered() -> None:
    """After the deadline at cruise power the pack can no longer hold the burst for 30 s; just
    before it, it can (fine steps re-check what the search found)."""
    est = _estimate(soc=0.35, res_scale=1.3)
    deadline = power_deadline_s(est, base_power_w=200.0, burst_power_w=300.0, burst_s=30.0,
                                horizon_s=2000.0)
    assert 0.0 < deadline < 2000.0
    assert _burst_survives(est, deadline - 5.0, 200.0, 300.0)
    assert not _burst_survives(est, deadline + 10.0, 200.0, 300.0)


def test_no_power_deadline_when_the_burst_stays_deliverable() -> None:
    """A modest burst on a well-charged pack: no deadline within the horizon."""
    est = _estimate(soc=0.9)
    assert math.isinf(power_deadline_s(est, base_power_w=250.0, burst_power_w=300.0,
                                       burst_s=30.0, horizon_s=300.0))


def test_a_good_guess_finds_the_same_deadline() -> None:
    """Started from the last answer's bracket, the bisection lands within its resolution of the
    full search; a wrong guess falls back to the full search."""
    est = _estimate(soc=0.35, res_scale=1.3)
    kwargs = dict(base_power_w=200.0, burst_power_w=300.0, burst_s=30.0, horizon_s=2000.0)
    full = power_deadline_s(est, **kwargs)  # type: ignore[arg-type]
    near = power_deadline_s(est, guess_s=full + 5.0, **kwargs)  # type: ignore[arg-type]
    wrong = power_deadline_s(est, guess_s=full + 500.0, **kwargs)  # type: ignore[arg-type]
    assert abs(near - full) <= 4.0 and abs(wrong - full) <= 4.0
