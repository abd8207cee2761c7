"""Wind from ground velocity and airspeed magnitude: |v_ground - w| = airspeed, least squares.

A multirotor reports airspeed without a direction, so one sample fixes only how far the wind
vector lies from the ground velocity; samples flown on different tracks pin it down. Hovering
samples (ground velocity ~0) give the wind's speed only, so they are kept in their own short
buffer and the solve is pulled towards the previous estimate, which keeps the direction through
long dwells.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from onboard.telemetry import TelemetrySample

MOVING_M_S = 1.0


@dataclass(frozen=True, slots=True, kw_only=True)
class WindEstimate:
    """Wind the air moves towards, ENU, with a 1-sigma per component."""

    time_s: float
    east_m_s: float
    north_m_s: float
    std_m_s: float
    samples: int

    @property
    def speed_m_s(self) -> float:
        return math.hypot(self.east_m_s, self.north_m_s)


class WindEstimator:
    """``update(sample, now_s)`` per sample; samples without airspeed are skipped."""

    def __init__(self, *, moving_window: int = 150, hover_window: int = 30,
                 prior_weight: float = 2.0) -> None:
        # Rows (v_east, v_north, airspeed), oldest first: the moving ones, then the hovering.
        self._moving = _Window(moving_window)
        self._hover = _Window(hover_window)
        self._prior_weight = prior_weight
        self._wind = np.zeros(2)
        self._std = 5.0
        self._estimate = WindEstimate(time_s=math.nan, east_m_s=0.0, north_m_s=0.0,
                                      std_m_s=5.0, samples=0)

    @property
    def estimate(self) -> WindEstimate:
        return self._estimate

    def update(self, sample: TelemetrySample, now_s: float) -> WindEstimate:
        if not math.isfinite(sample.airspeed_m_s):
            return self._estimate
        row = (sample.velocity_enu_m_s[0], sample.velocity_enu_m_s[1], sample.airspeed_m_s)
        (self._moving if sample.ground_speed_m_s > MOVING_M_S else self._hover).append(row)
        data = np.concatenate((self._moving.rows, self._hover.rows))
        w = self._wind.copy()
        for _ in range(3):
            rel = w[None, :] - data[:, :2]
            dist = np.maximum(np.hypot(rel[:, 0], rel[:, 1]), 1e-3)
            resid = dist - data[:, 2]
            jac = rel / dist[:, None]
            # The prior keeps the solve well posed when every sample is a hover.
            a = jac.T @ jac + self._prior_weight * np.eye(2)
            g = jac.T @ resid + self._prior_weight * (w - self._wind)
            w = w - np.linalg.solve(a, g)
        rel = w[None, :] - data[:, :2]
        resid = np.hypot(rel[:, 0], rel[:, 1]) - data[:, 2]
        sigma = float(np.sqrt(np.mean(resid**2) + 0.01))
        self._wind = w
        self._std = sigma / math.sqrt(max(len(self._moving), 1))
        self._estimate = WindEstimate(time_s=now_s, east_m_s=float(w[0]), north_m_s=float(w[1]),
                                      std_m_s=max(self._std, 0.05), samples=len(data))
        return self._estimate


class _Window:
    """The last ``size`` rows of three floats, oldest first, kept in one array (a solve per
    sample reads them all, and rebuilding an array from tuples each time cost more than it)."""

    def __init__(self, size: int) -> None:
        if size < 1:
            raise ValueError(f"a wind sample window needs at least one row, got {size!r}")
        self._buf = np.empty((size, 3))
        self._n = 0

    def append(self, row: tuple[float, float, float]) -> None:
        if self._n == len(self._buf):
            self._buf[:-1] = self._buf[1:]
            self._n -= 1
        self._buf[self._n] = row
        self._n += 1

    def __len__(self) -> int:
        return self._n

    @property
    def rows(self) -> np.ndarray:
        return self._buf[: self._n]
