from __future__ import annotations

import pytest

from gcs.replan.ga.params import GAParams
from gcs.replan.ga.rates import Rates, Regime, adapt_rates, classify

_P = GAParams()
_MID = Rates(crossover=0.6, mutation=0.3, elitism=0.3)


@pytest.mark.parametrize(("mean", "sim", "since", "regime"), [
    (4.0, 0.1, 1, Regime.EXPLORE),  # below target
    (12.0, 0.6, 1, Regime.EXPLORE),  # target reached, low diversity
    (12.0, 0.1, 1, Regime.EXPLOIT),  # target reached, improving
    (12.0, 0.1, 7, Regime.STAGNANT),  # target reached, not improving
])
def test_regimes(mean: float, sim: float, since: int, regime: Regime) -> None:
    """Mean fitness against target, similarity and generations since improvement pick a regime."""
    assert classify(mean_fitness=mean, target=10.0, similarity=sim, since_improvement=since,
                    params=_P) is regime


def test_explore_raises_crossover_and_mutation_and_lowers_elitism() -> None:
    """Below target or low diversity: crossover and mutation + alpha, elitism - beta."""
    out = adapt_rates(_MID, Regime.EXPLORE, _P)
    assert (out.crossover, out.mutation, out.elitism) == pytest.approx((0.65, 0.35, 0.28))


def test_exploit_lowers_crossover_and_mutation_and_raises_elitism() -> None:
    """Target reached and improving: crossover and mutation - alpha, elitism + beta."""
    out = adapt_rates(_MID, Regime.EXPLOIT, _P)
    assert (out.crossover, out.mutation, out.elitism) == pytest.approx((0.55, 0.25, 0.32))


def test_stagnant_returns_crossover_and_elitism_to_initial_and_raises_mutation() -> None:
    """Target reached, not improving: crossover and elitism step toward Table 1, mutation up."""
    start = Rates(crossover=0.6, mutation=0.3, elitism=0.31)
    out = adapt_rates(start, Regime.STAGNANT, _P)
    # Crossover 0.6 -> 1.0 by one alpha; elitism 0.31 -> 0.30 reached without overshoot.
    assert (out.crossover, out.mutation, out.elitism) == pytest.approx((0.65, 0.35, 0.30))


def test_rates_stay_within_bounds() -> None:
    """Repeated steps saturate at the configured bounds instead of leaving [0, 1]."""
    rates = _MID
    for _ in range(40):
        rates = adapt_rates(rates, Regime.EXPLORE, _P)
    assert (rates.crossover, rates.mutation, rates.elitism) == (1.0, 1.0, _P.elitism_bounds[0])
