"""Wind at the vehicle: the scenario's steady wind plus small gusts (a seeded Gauss-Markov process).

Gusts change power (through airspeed), never the track: the position controller holds ground
speed. With ``gust_sigma_m_s = 0`` the wind is exactly the scenario's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True, kw_only=True)
class WindModel:
    mean_east_m_s: float
    mean_north_m_s: float
    gust_sigma_m_s: float = 0.3
    gust_time_constant_s: float = 8.0

    def __post_init__(self) -> None:
        for name in ("mean_east_m_s", "mean_north_m_s"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"WindModel.{name} must be finite")
        if not (math.isfinite(self.gust_sigma_m_s) and self.gust_sigma_m_s >= 0):
            raise ValueError(f"gust_sigma_m_s must be >= 0, got {self.gust_sigma_m_s!r}")
        if not (math.isfinite(self.gust_time_constant_s) and self.gust_time_constant_s > 0):
            raise ValueError("gust_time_constant_s must be > 0")


@dataclass(frozen=True, slots=True, kw_only=True)
class Gust:
    east_m_s: float = 0.0
    north_m_s: float = 0.0


def step_gust(gust: Gust, model: WindModel, *, dt_s: float, rng: np.random.Generator) -> Gust:
    """First-order Gauss-Markov: stationary standard deviation ``gust_sigma_m_s`` per axis."""
    if model.gust_sigma_m_s == 0.0:
        return gust
    keep = math.exp(-dt_s / model.gust_time_constant_s)
    kick = model.gust_sigma_m_s * math.sqrt(1.0 - keep * keep)
    de, dn = rng.standard_normal(2)
    return Gust(east_m_s=gust.east_m_s * keep + kick * float(de),
                north_m_s=gust.north_m_s * keep + kick * float(dn))


def wind_at(model: WindModel, gust: Gust) -> tuple[float, float]:
    return model.mean_east_m_s + gust.east_m_s, model.mean_north_m_s + gust.north_m_s
