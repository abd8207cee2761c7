"""Remaining useful life: when the pack reaches cut-off under the planned load.

The filter's per-group Gaussians are sampled (a small Monte Carlo, the mean always the first
draw) and each draw's groups are flown forward together through the power profile: the groups
carry one current, the one that delivers the planned power at the pack's sagging voltage, and a
draw ends when its weakest group falls to cut-off or the pack can no longer deliver the power.
The spread of the draws' end times is the uncertainty band.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from onboard.estimators.battery import CAP, EXTRA, RES, SOC, V1, BatteryEstimate
from onboard.estimators.cell_model import ocv_v, series_resistance_factor

Array = NDArray[np.float64]
_SECONDS_PER_HOUR = 3600.0


@dataclass(frozen=True, slots=True, kw_only=True)
class PowerProfile:
    """Planned electrical load: consecutive (duration, power) pieces, then ``tail_power_w``."""

    durations_s: tuple[float, ...]
    power_w: tuple[float, ...]
    tail_power_w: float

    def __post_init__(self) -> None:
        if len(self.durations_s) != len(self.power_w):
            raise ValueError("PowerProfile needs one power per duration")
        if any(d < 0 for d in self.durations_s) or any(p < 0 for p in self.power_w):
            raise ValueError("PowerProfile durations and powers must be >= 0")
        if not (math.isfinite(self.tail_power_w) and self.tail_power_w > 0):
            raise ValueError(f"tail_power_w must be > 0, got {self.tail_power_w!r}")

    @staticmethod
    def constant(power_w: float) -> PowerProfile:
        return PowerProfile(durations_s=(), power_w=(), tail_power_w=power_w)

    def sample(self, times_s: Array) -> Array:
        """The planned power at each time from now (vectorised)."""
        edges = np.cumsum(self.durations_s)
        values = np.append(np.asarray(self.power_w, dtype=np.float64), self.tail_power_w)
        return values[np.searchsorted(edges, times_s, side="right")]

    def energy_wh(self, duration_s: float) -> float:
        """Planned energy over the first ``duration_s``."""
        t = 0.0
        total = 0.0
        for d, p in zip(self.durations_s, self.power_w, strict=True):
            take = min(d, max(duration_s - t, 0.0))
            total += take * p
            t += d
        total += max(duration_s - t, 0.0) * self.tail_power_w
        return total / _SECONDS_PER_HOUR


@dataclass(frozen=True, slots=True, kw_only=True)
class EodPrediction:
    """End of discharge under a profile, in vehicle time, with its spread over the draws."""

    now_s: float
    eod_s: float  # the mean draw's end of discharge (absolute vehicle time)
    time_left_s: float
    time_left_std_s: float
    time_left_p05_s: float
    time_left_p95_s: float
    energy_left_wh: float  # load energy delivered until cut-off by the mean draw
    energy_left_std_wh: float
    reached_cutoff: bool  # False when the horizon ran out first


def predict_eod(
    estimate: BatteryEstimate,
    profile: PowerProfile,
    *,
    rng: np.random.Generator,
    draws: int = 24,
    max_step_s: float = 10.0,
    horizon_s: float = 3.0 * 3600.0,
) -> EodPrediction:
    """Fly ``draws`` samples of the filter state through ``profile`` to cut-off.

    Steps follow the profile's pieces (split to at most ``max_step_s``), so a short burst of
    high power is flown as such: those bursts are where a tired pack reaches cut-off first. Each
    step solves the power balance at the step's end voltage, the R-C pair included.
    """
    act = np.array(estimate.active)
    x = _draw_states(estimate.mean[act], estimate.cov[act], rng, draws)  # (draws, groups, 5)
    cell = estimate.cell
    live = np.array(estimate.parallel_live, dtype=np.float64)[act][None, :]
    cap_ah = live * cell.capacity_ah * np.maximum(x[..., CAP], 0.2)
    r_scale = np.maximum(x[..., RES], 0.2)
    r0 = cell.r0_ohm / live * r_scale
    r1 = cell.r1_ohm / live * r_scale
    extra = x[..., EXTRA]
    soc, v1 = x[..., SOC].copy(), x[..., V1].copy()
    step_s, step_w = _steps(profile, max_step_s, horizon_s)
    end_s = np.full(draws, np.nan)
    energy = np.zeros(draws)
    alive = np.ones(draws, dtype=bool)
    margin = (ocv_v(soc) - extra * r0 * series_resistance_factor(soc, cell) - v1
              - cell.cutoff_v).min(axis=1)
    t = 0.0
    for dt, p in zip(step_s, step_w, strict=True):
        keep = math.exp(-dt / cell.tau1_s)
        z = r0 * series_resistance_factor(soc, cell) + r1 * (1.0 - keep)
        free = ocv_v(soc) - v1 * keep - extra * z
        a = free.sum(axis=1)
        b = z.sum(axis=1)
        disc = a * a - 4.0 * b * p
        collapsed = disc <= 0.0
        i_load = np.where(collapsed, a / (2.0 * b),
                          2.0 * p / (a + np.sqrt(np.maximum(disc, 0.0))))
        i = i_load[:, None] + extra
        new_margin = (free - i_load[:, None] * z - cell.cutoff_v).min(axis=1)
        soc = soc - i * dt / (_SECONDS_PER_HOUR * cap_ah)
        v1 = v1 * keep + i * r1 * (1.0 - keep)
        ending = alive & ((new_margin <= 0.0) | collapsed)
        frac = np.where(margin > new_margin,
                        np.clip(margin / np.where(margin > new_margin, margin - new_margin, 1.0),
                                0.0, 1.0), 1.0)
        frac = np.where(collapsed, 0.0, frac)
        end_s = np.where(ending, t + frac * dt, end_s)
        energy += np.where(alive, p * dt * np.where(ending, frac, 1.0), 0.0)
        alive &= ~ending
        margin = new_margin
        t += dt
        if not alive.any():
            break
    reached = bool(np.isfinite(end_s[0]))
    end_s = np.where(np.isfinite(end_s), end_s, t)
    energy_wh = energy / _SECONDS_PER_HOUR
    return EodPrediction(
        now_s=estimate.time_s, eod_s=estimate.time_s + float(end_s[0]),
        time_left_s=float(end_s[0]), time_left_std_s=float(np.std(end_s)),
        time_left_p05_s=float(np.percentile(end_s, 5)),
        time_left_p95_s=float(np.percentile(end_s, 95)),
        energy_left_wh=float(energy_wh[0]), energy_left_std_wh=float(np.std(energy_wh)),
        reached_cutoff=reached,
    )


def _steps(profile: PowerProfile, max_step_s: float, horizon_s: float) -> tuple[list[float], list[float]]:
    """(duration, power) steps: the profile's pieces split to ``max_step_s``, then the tail."""
    steps: list[float] = []
    powers: list[float] = []
    total = 0.0
    pieces = [*zip(profile.durations_s, profile.power_w, strict=True),
              (max(horizon_s - sum(profile.durations_s), 0.0), profile.tail_power_w)]
    for d, p in pieces:
        if d <= 0 or total >= horizon_s:
            continue
        n = max(int(math.ceil(d / max_step_s)), 1)
        steps += [d / n] * n
        powers += [p] * n
        total += d
    return steps, powers


def _draw_states(mean: Array, cov: Array, rng: np.random.Generator, draws: int) -> Array:
    groups, n = mean.shape
    sym = 0.5 * (cov + np.swapaxes(cov, -1, -2)) + 1e-12 * np.eye(n)
    root = np.linalg.cholesky(sym)
    z = rng.standard_normal((draws, groups, n))
    z[0] = 0.0
    return mean[None] + np.einsum("gnm,dgm->dgn", root, z)
