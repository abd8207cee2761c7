"""Aging by past flights: capacity fade, resistance growth and cell-to-cell spread.

The curves are linear in the flight count ``n``, which is how high-rate Li-ion cells behave over
their first few hundred cycles, before the knee:

    capacity factor   k(n) = 1 - capacity_fade_per_flight * n         (default 0.15 %/flight)
    resistance factor r(n) = 1 + resistance_growth_per_flight * n     (default 0.30 %/flight)

so a pack at 40 flights has 94 % of its capacity and 112 % of its resistance, at 80 flights 88 %
and 124 %. Each cell then gets its own multiplier ``1 + sigma(n) z`` with ``z`` a standard normal
clipped to +-``spread_clip`` and ``sigma(n) = sigma_new + sigma_per_flight * n``: cells leave the
factory slightly different and drift apart with use. The draws come from the caller's generator
in a fixed order (capacity then resistance, row-major), so one seed always gives one pack.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, slots=True, kw_only=True)
class AgingParams:
    """How flights age a cell; see the module docstring for the curves."""

    capacity_fade_per_flight: float = 0.0015
    resistance_growth_per_flight: float = 0.003
    capacity_spread_new: float = 0.01
    capacity_spread_per_flight: float = 0.0002
    resistance_spread_new: float = 0.03
    resistance_spread_per_flight: float = 0.0003
    spread_clip: float = 3.0
    max_flights: int = 300  # the linear curves are not credible past the knee

    def __post_init__(self) -> None:
        for name in (
            "capacity_fade_per_flight", "resistance_growth_per_flight", "capacity_spread_new",
            "capacity_spread_per_flight", "resistance_spread_new", "resistance_spread_per_flight",
            "spread_clip",
        ):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"AgingParams.{name} must be >= 0, got {value!r}")
        if self.max_flights < 0:
            raise ValueError(f"AgingParams.max_flights must be >= 0, got {self.max_flights!r}")
        worst_k = 1.0 - self.capacity_fade_per_flight * self.max_flights
        worst_spread = (
            self.capacity_spread_new + self.capacity_spread_per_flight * self.max_flights
        ) * self.spread_clip
        if worst_k * (1.0 - worst_spread) <= 0.2:
            raise ValueError("AgingParams would fade a cell below 20 % capacity by max_flights")
        if (self.resistance_spread_new + self.resistance_spread_per_flight * self.max_flights) * (
            self.spread_clip
        ) >= 0.8:
            raise ValueError("AgingParams resistance spread too wide: a cell could reach ~0 ohm")


def mean_factors(aging: AgingParams, *, past_flights: int) -> tuple[float, float]:
    """(capacity factor, resistance factor) of the average cell after ``past_flights``."""
    _check_flights(aging, past_flights)
    return (
        1.0 - aging.capacity_fade_per_flight * past_flights,
        1.0 + aging.resistance_growth_per_flight * past_flights,
    )


def cell_factors(
    aging: AgingParams,
    *,
    past_flights: int,
    shape: tuple[int, int],
    rng: np.random.Generator,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per-cell (capacity, resistance) factors, shaped (series, parallel)."""
    k_mean, r_mean = mean_factors(aging, past_flights=past_flights)
    clip = aging.spread_clip
    z_capacity = np.clip(rng.standard_normal(shape), -clip, clip)
    z_resistance = np.clip(rng.standard_normal(shape), -clip, clip)
    sigma_k = aging.capacity_spread_new + aging.capacity_spread_per_flight * past_flights
    sigma_r = aging.resistance_spread_new + aging.resistance_spread_per_flight * past_flights
    return k_mean * (1.0 + sigma_k * z_capacity), r_mean * (1.0 + sigma_r * z_resistance)


def _check_flights(aging: AgingParams, past_flights: int) -> None:
    if not 0 <= past_flights <= aging.max_flights:
        raise ValueError(
            f"past_flights must be in 0..{aging.max_flights}, got {past_flights!r}"
        )
