"""The shipped end of discharge and power deadline against the reference implementation (one
draw at a time, a scalar bisection: tests/onboard/estimators/_reference_rul.py)."""

from __future__ import annotations

import itertools
import math

import numpy as np

from onboard.estimators.battery import CAP, EXTRA, RES, SOC, V1, BatteryEstimate
from onboard.estimators.cell_model import NEW_CELL
from onboard.estimators.rul import PowerProfile, power_deadline_s, predict_eod
from tests.onboard.estimators._reference_rul import (
    reference_power_deadline_s, reference_predict_eod,
)


def _estimate(*, soc: float, res_scale: float, extra_a: float = 0.0,
              lost_group: int | None = None) -> BatteryEstimate:
    """4S4P with a little spread between the groups; an unsensed draw and a shorted group at
    will."""
    mean = np.zeros((4, 5))
    mean[:, SOC] = soc + np.array([0.0, 0.012, -0.009, 0.004])
    mean[:, V1] = 0.04
    mean[:, CAP] = 0.92
    mean[:, RES] = res_scale
    mean[:, EXTRA] = extra_a
    cov = np.tile(np.diag([0.01**2, 0.005**2, 0.02**2, 0.03**2, 1e-8]), (4, 1, 1))
    active = tuple(g != lost_group for g in range(4))
    return BatteryEstimate(time_s=50.0, active=active, parallel_live=(4,) * 4, cell=NEW_CELL,
                           mean=mean, cov=cov, innovation_v=np.zeros(4),
                           innovation_std_v=np.full(4, 0.01), current_a=20.0, started_s=0.0)


STATES = [
    dict(soc=soc, res_scale=res, **variant)
    for soc, res in itertools.product((0.12, 0.2, 0.3, 0.45, 0.7), (1.0, 1.45))
    for variant in ({}, {"extra_a": 1.5}, {"lost_group": 2})
]


def test_power_deadline_equals_the_bisection_on_a_grid_of_states() -> None:
    """Full searches and guessed brackets (near and wrong) land on the reference's very answer:
    the same grid point of the same bisection, so within its resolution and on the same side."""
    checked = finite = 0
    for k, state in enumerate(STATES):
        est = _estimate(**state)  # type: ignore[arg-type]
        base_w, burst_w, burst_s = ((200.0, 300.0, 30.0), (260.0, 390.0, 10.0))[k % 2]
        kwargs = dict(base_power_w=base_w, burst_power_w=burst_w, burst_s=burst_s,
                      horizon_s=2400.0)
        full = reference_power_deadline_s(est, **kwargs)  # type: ignore[arg-type]
        assert power_deadline_s(est, **kwargs) == full  # type: ignore[arg-type]
        checked += 1
        if math.isfinite(full):
            finite += 1
            for guess in (full + 3.0, full + 300.0):
                want = reference_power_deadline_s(est, guess_s=guess, **kwargs)  # type: ignore[arg-type]
                assert power_deadline_s(est, guess_s=guess, **kwargs) == want  # type: ignore[arg-type]
                checked += 1
    assert finite >= len(STATES) // 2 and checked > 45


def test_end_of_discharge_equals_the_reference_on_a_grid_of_states() -> None:
    """64 draws through a mission-like profile: every field of the prediction, bit for bit."""
    rng = np.random.default_rng(4)
    durations, powers = [], []
    for _ in range(12):
        durations += [float(rng.uniform(2, 8)), float(rng.uniform(10, 60)), 30.0]
        powers += [380.0, float(rng.uniform(250, 300)), 290.0]
    profile = PowerProfile(durations_s=tuple(durations), power_w=tuple(powers),
                           tail_power_w=290.0)
    for k, state in enumerate(STATES[::3]):
        est = _estimate(**state)  # type: ignore[arg-type]
        new = predict_eod(est, profile, rng=np.random.default_rng(k), draws=64)
        old = reference_predict_eod(est, profile, rng=np.random.default_rng(k), draws=64)
        assert new == old
