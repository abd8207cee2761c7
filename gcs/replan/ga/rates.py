"""Modification C: the adaptive crossover, mutation and elitism rates of section 4.2."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from gcs.replan.ga.params import GAParams


class Regime(Enum):
    EXPLORE = "below target or low diversity"
    EXPLOIT = "target reached and improving"
    STAGNANT = "target reached, not improving"


@dataclass(frozen=True, slots=True, kw_only=True)
class Rates:
    crossover: float
    mutation: float
    elitism: float


def initial_rates(params: GAParams) -> Rates:
    return Rates(crossover=params.crossover_rate, mutation=params.mutation_rate,
                 elitism=params.elitism_rate)


def classify(*, mean_fitness: float, target: float, similarity: float, since_improvement: int,
             params: GAParams) -> Regime:
    """The three regimes; "not improving" with the target reached is the third, not the first.

    The text lists "isn't improving" under the first regime too, which would leave the third one
    unreachable, so the first regime is: below target, or similarity above the low-diversity mark.
    """
    if mean_fitness < target or similarity > params.low_diversity_similarity:
        return Regime.EXPLORE
    if since_improvement <= params.improving_window:
        return Regime.EXPLOIT
    return Regime.STAGNANT


def _clip(value: float, bounds: tuple[float, float]) -> float:
    return min(max(value, bounds[0]), bounds[1])


def _toward(value: float, goal: float, step: float) -> float:
    return value + max(-step, min(step, goal - value))


def adapt_rates(rates: Rates, regime: Regime, params: GAParams) -> Rates:
    """One step: alpha moves crossover and mutation, beta elitism; clipped to the bounds."""
    a, b = params.alpha, params.beta
    if regime is Regime.EXPLORE:
        x, mu, e = rates.crossover + a, rates.mutation + a, rates.elitism - b
    elif regime is Regime.EXPLOIT:
        x, mu, e = rates.crossover - a, rates.mutation - a, rates.elitism + b
    else:
        x = _toward(rates.crossover, params.crossover_rate, a)
        e = _toward(rates.elitism, params.elitism_rate, b)
        mu = rates.mutation + a
    return Rates(crossover=_clip(x, params.crossover_bounds),
                 mutation=_clip(mu, params.mutation_bounds),
                 elitism=_clip(e, params.elitism_bounds))
