"""Aging by past flights: capacity fades, resistance grows, cells drift apart."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from mavlink_sim.battery import AgingParams, PackSpec, PackState, endurance, new_pack
from mavlink_sim.battery.aging import mean_factors

FLIGHTS = list(range(0, 121, 10))


def packs_by_flights() -> list[PackState]:
    return [new_pack(PackSpec(), past_flights=n, rng=np.random.default_rng(11)) for n in FLIGHTS]


def test_capacity_falls_monotonically_with_flights() -> None:
    """The same cells (same seed) lose capacity, cell by cell, with every ten flights."""
    caps = np.array([p.bank.capacity_c for p in packs_by_flights()])
    assert (np.diff(caps, axis=0) < 0).all()


def test_resistance_grows_monotonically_with_flights() -> None:
    """The same cells gain series resistance, cell by cell, with every ten flights."""
    res = np.array([p.bank.rs_ohm for p in packs_by_flights()])
    assert (np.diff(res, axis=0) > 0).all()


def test_mean_curves_match_the_documented_rates() -> None:
    """At 80 flights the average cell keeps 88 % capacity and has 124 % resistance."""
    assert mean_factors(AgingParams(), past_flights=80) == pytest.approx((0.88, 1.24))


def test_spread_widens_with_flights() -> None:
    """Cell-to-cell capacity spread is wider at 80 flights than new."""
    new, old = (new_pack(PackSpec(), past_flights=n, rng=np.random.default_rng(5)) for n in (0, 80))
    spread = [np.std(p.bank.capacity_c) / np.mean(p.bank.capacity_c) for p in (new, old)]
    assert spread[1] > 1.5 * spread[0]


def test_older_packs_fly_shorter_at_180_w() -> None:
    """Time to cut-off at 180 W shrinks from 0 to 40 to 80 past flights."""
    times = [
        endurance(new_pack(PackSpec(), past_flights=n, rng=np.random.default_rng(5)),
                  power_w=180.0, dt_s=2.0).time_s
        for n in (0, 40, 80)
    ]
    assert times[0] > times[1] > times[2]


@pytest.mark.parametrize(
    "kwargs",
    [{"capacity_fade_per_flight": -0.001}, {"capacity_fade_per_flight": 0.003},
     {"resistance_spread_new": 0.3}, {"max_flights": -1}],
)
def test_aging_params_reject_unphysical_curves(kwargs: dict[str, Any]) -> None:
    """Negative rates, fades that empty a cell, spreads that zero a resistance raise ValueError."""
    with pytest.raises(ValueError):
        AgingParams(**kwargs)
