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
        v_east, v_north, airspeed = np.concatenate((self._moving.columns, self._hover.columns),
                                                   axis=1)
        prior = self._prior_weight
        last_e, last_n = float(self._wind[0]), float(self._wind[1])
        e, n = last_e, last_n
        for _ in range(3):
            rel_e, rel_n = e - v_east, n - v_north
            dist = np.maximum(np.hypot(rel_e, rel_n), 1e-3)
            resid = dist - airspeed
            jac_e, jac_n = rel_e / dist, rel_n / dist
            # The normal equations (2 x 2) solved in closed form; the prior keeps them well
            # posed when every sample is a hover.
            a_ee = float(jac_e @ jac_e) + prior
            a_en = float(jac_e @ jac_n)
            a_nn = float(jac_n @ jac_n) + prior
            g_e = float(jac_e @ resid) + prior * (e - last_e)
            g_n = float(jac_n @ resid) + prior * (n - last_n)
            det = a_ee * a_nn - a_en * a_en
            e -= (a_nn * g_e - a_en * g_n) / det
            n -= (a_ee * g_n - a_en * g_e) / det
        resid = np.hypot(e - v_east, n - v_north) - airspeed
        sigma = math.sqrt(float(resid @ resid) / len(resid) + 0.01)
        self._wind = np.array([e, n])
        self._std = sigma / math.sqrt(max(len(self._moving), 1))
        self._estimate = WindEstimate(time_s=now_s, east_m_s=e, north_m_s=n,
                                      std_m_s=max(self._std, 0.05), samples=len(resid))
        return self._estimate


class _Window:
    """The last ``size`` rows of three floats, oldest first, kept in one array column by column
    (a solve per sample reads each quantity over every row)."""

    def __init__(self, size: int) -> None:
        if size < 1:
            raise ValueError(f"a wind sample window needs at least one row, got {size!r}")
        self._buf = np.empty((3, size))
        self._n = 0

    def append(self, row: tuple[float, float, float]) -> None:
        if self._n == self._buf.shape[1]:
            self._buf[:, :-1] = self._buf[:, 1:]
            self._n -= 1
        self._buf[:, self._n] = row
        self._n += 1

    def __len__(self) -> int:
        return self._n

    @property
    def columns(self) -> np.ndarray:
        """(3, rows): east and north ground velocity and airspeed, oldest first."""
        return self._buf[:, : self._n]
