"""The end-of-discharge prediction and the power deadline as they were written first: one
draw at a time through a scalar bisection. The reference the equality tests and
``bench/bench_onboard.py cycle`` compare the estimators against. Not used by the product."""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
from numpy.typing import NDArray

import onboard.monitor
from onboard.estimators.battery import CAP, EXTRA, RES, SOC, V1, BatteryEstimate
from onboard.estimators.cell_model import ocv_v
from onboard.estimators.rul import (
    COARSE_STEP_S, GUARD_SOC, GUARD_V, EodPrediction, PowerProfile,
)

Array = NDArray[np.float64]
_SECONDS_PER_HOUR = 3600.0


def reference_predict_eod(
    estimate: BatteryEstimate,
    profile: PowerProfile,
    *,
    rng: np.random.Generator,
    draws: int = 24,
    max_step_s: float = 10.0,
    coarse_step_s: float = COARSE_STEP_S,
    horizon_s: float = 3.0 * 3600.0,
) -> EodPrediction:
    """Fly ``draws`` samples of the filter state through ``profile`` to cut-off.

    Through the profile's pieces the draws share one clock. Far from cut-off it takes coarse
    steps of ``coarse_step_s`` at the profile's mean power over the step, the load current
    corrected for the power's spread within it (the current is convex in the power, so bursts
    draw more charge than their mean would), the open-circuit voltage taken half way through
    the step. A coarse step is rejected, and that stretch flown in fine steps, when its highest
    power would bring any draw's weakest group within ``GUARD_V`` of cut-off (or could not be
    delivered), or it would end with a group below ``GUARD_SOC``. Fine steps are the profile's
    pieces split to at most ``max_step_s``, so a short burst of high power is flown as such:
    those bursts are where a tired pack reaches cut-off first. In the constant tail each draw
    keeps its own clock, coarse until that draw nears cut-off, so the draws' spread does not
    make every draw take fine steps. Every step solves the power balance at the step's end
    voltage, the R-C pair included.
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
    hidden = bool(np.any(extra != 0.0))  # an unsensed draw: its terms, else skip them
    soc, v1 = x[..., SOC].copy(), x[..., V1].copy()
    load = _Load(profile, horizon_s)
    soc_per_as = 1.0 / (_SECONDS_PER_HOUR * cap_ah)
    gain, rate, cutoff, tau = cell.low_soc_gain, cell.low_soc_rate, cell.cutoff_v, cell.tau1_s
    end_s = np.full(draws, np.nan)
    alive = np.ones(draws, dtype=bool)

    def resistance(soc: Array) -> Array:
        return r0 * (1.0 + gain * np.exp(-rate * np.maximum(soc, -0.05)))

    margin = (ocv_v(soc) - extra * resistance(soc) - v1 - cutoff).min(axis=1)
    t, fine_until = 0.0, 0.0
    i_last = np.zeros((draws, 1))
    tail_s = min(load.tail_start_s, horizon_s)
    while t < tail_s - 1e-6:
        fine = t < fine_until - 1e-6
        if fine:
            dt, p, spread, p_peak = load.piece(t, min(max_step_s, tail_s - t))
        else:
            dt, p, spread, p_peak = load.span(t, min(coarse_step_s, tail_s - t))
        keep = math.exp(-dt / tau)
        # A coarse step sees the cell half way through it (at the last step's current).
        at = soc if fine else soc - (0.5 * dt) * i_last * soc_per_as
        z = resistance(at) + r1 * (1.0 - keep)
        free = ocv_v(at) - v1 * keep
        if hidden:
            free -= extra * z
        a = free.sum(axis=1)
        b = z.sum(axis=1)
        disc = a * a - 4.0 * b * p
        if fine:
            collapsed = disc <= 0.0
            i_load = 2.0 * p / (a + np.sqrt(np.maximum(disc, 0.0)))
            if collapsed.any():
                i_load = np.where(collapsed, a / (2.0 * b), i_load)
        else:
            # Reject the span (fly it in fine steps) near cut-off: at its highest power any
            # draw within GUARD_V of cut-off or unable to deliver, or a group below GUARD_SOC.
            disc_peak = a * a - 4.0 * b * p_peak
            if (disc_peak[alive] <= 0.0).any() or (disc[alive] <= 0.0).any():
                fine_until = t + dt
                continue
            i_peak = 2.0 * p_peak / (a + np.sqrt(np.maximum(disc_peak, 0.0)))
            peak_margin = (free - i_peak[:, None] * z).min(axis=1) - cutoff
            root = np.sqrt(np.maximum(disc, 1e-12))
            # The span's mean current for a power that varies within it (second order).
            i_load = 2.0 * p / (a + root) + b * spread / root**3
            i = i_load[:, None] + extra if hidden else i_load[:, None]
            new_soc = soc - i * (dt * soc_per_as)
            if (peak_margin[alive] < GUARD_V).any() or new_soc[alive].min() < GUARD_SOC:
                fine_until = t + dt
                continue
            soc = np.where(alive[:, None], new_soc, soc)
            i_last = np.where(alive[:, None], i, 0.0)
            v1 = v1 * keep + i * r1 * (1.0 - keep)
            margin = (free - i_load[:, None] * z).min(axis=1) - cutoff
            t += dt
            continue
        i = i_load[:, None] + extra if hidden else i_load[:, None]
        new_margin = (free - i_load[:, None] * z).min(axis=1) - cutoff
        # A draw that has ended stays where it ended (flown on, its voltage would collapse).
        soc = np.where(alive[:, None], soc - i * (dt * soc_per_as), soc)
        v1 = v1 * keep + i * r1 * (1.0 - keep)
        ending = alive & ((new_margin <= 0.0) | collapsed)
        if ending.any():
            drop = margin - new_margin
            frac = np.where(drop > 0.0,
                            np.clip(margin / np.where(drop > 0.0, drop, 1.0), 0.0, 1.0), 1.0)
            frac = np.where(collapsed, 0.0, frac)
            end_s = np.where(ending, t + frac * dt, end_s)
            alive &= ~ending
        i_last = np.where(alive[:, None], i, 0.0)
        margin = new_margin
        t += dt
        if not alive.any():
            break
    # The tail's constant power: each draw on its own clock, coarse until it nears cut-off.
    clock = np.full(draws, t)
    fine = np.zeros(draws, dtype=bool)
    p = profile.tail_power_w
    while alive.any():
        dt = np.maximum(np.minimum(np.where(fine, max_step_s, coarse_step_s), horizon_s - clock),
                        1e-9)
        keep = np.exp(-dt / tau)[:, None]
        at = soc - np.where(fine, 0.0, 0.5 * dt)[:, None] * i_last * soc_per_as
        z = resistance(at) + r1 * (1.0 - keep)
        free = ocv_v(at) - v1 * keep
        if hidden:
            free -= extra * z
        a = free.sum(axis=1)
        b = z.sum(axis=1)
        disc = a * a - 4.0 * b * p
        collapsed = disc <= 0.0
        i_load = np.where(collapsed, a / (2.0 * b),
                          2.0 * p / (a + np.sqrt(np.maximum(disc, 0.0))))
        i = i_load[:, None] + extra if hidden else i_load[:, None]
        new_margin = (free - i_load[:, None] * z).min(axis=1) - cutoff
        new_soc = soc - i * (dt[:, None] * soc_per_as)
        refine = alive & ~fine & (collapsed | (new_margin < GUARD_V)
                                  | (new_soc.min(axis=1) < GUARD_SOC))
        fine |= refine
        take = alive & ~refine
        ending = take & ((new_margin <= 0.0) | collapsed)
        if ending.any():
            drop = margin - new_margin
            frac = np.where(drop > 0.0,
                            np.clip(margin / np.where(drop > 0.0, drop, 1.0), 0.0, 1.0), 1.0)
            frac = np.where(collapsed, 0.0, frac)
            end_s = np.where(ending, clock + frac * dt, end_s)
        soc = np.where(take[:, None], new_soc, soc)
        i_last = np.where(take[:, None], i, i_last)
        v1 = np.where(take[:, None], v1 * keep + i * r1 * (1.0 - keep), v1)
        margin = np.where(take, new_margin, margin)
        clock = np.where(take, clock + dt, clock)
        alive &= ~ending & (clock < horizon_s - 1e-6)
    reached = bool(np.isfinite(end_s[0]))
    end_s = np.where(np.isfinite(end_s), end_s, clock)
    energy_wh = load.energy_j(end_s) / _SECONDS_PER_HOUR
    return EodPrediction(
        now_s=estimate.time_s, eod_s=estimate.time_s + float(end_s[0]),
        time_left_s=float(end_s[0]), time_left_std_s=float(np.std(end_s)),
        time_left_p05_s=float(np.percentile(end_s, 5)),
        time_left_p95_s=float(np.percentile(end_s, 95)),
        energy_left_wh=float(energy_wh[0]), energy_left_std_wh=float(np.std(energy_wh)),
        reached_cutoff=reached,
    )


class _Load:
    """The planned load as pieces on one clock: a piece's stretch, or a span's mean and peak."""

    def __init__(self, profile: PowerProfile, horizon_s: float) -> None:
        pieces = [(d, p) for d, p in zip(profile.durations_s, profile.power_w, strict=True)
                  if d > 0]
        edges = [0.0]
        for d, _ in pieces:
            edges.append(edges[-1] + d)
        edges.append(max(horizon_s, edges[-1]) + 1.0)  # the tail, past the horizon
        self._edges = edges
        self.tail_start_s = edges[-2]
        self._power = [p for _, p in pieces] + [profile.tail_power_w]
        # Energy (J) and the integral of the power squared (W^2 s) at each edge.
        self._energy, self._square = [0.0], [0.0]
        for k, p in enumerate(self._power):
            span = edges[k + 1] - edges[k]
            self._energy.append(self._energy[-1] + p * span)
            self._square.append(self._square[-1] + p * p * span)

    def energy_j(self, times_s: Array) -> Array:
        """Energy the load has drawn by each time (J)."""
        return np.interp(times_s, self._edges, self._energy)

    def piece(self, t: float, most_s: float) -> tuple[float, float, float, float]:
        """(dt, power, 0, power): to the end of the piece at ``t``, at most ``most_s``."""
        k = self._index(t)
        dt = max(min(most_s, self._edges[k + 1] - t), 1e-9)
        return dt, self._power[k], 0.0, self._power[k]

    def span(self, t: float, dt_s: float) -> tuple[float, float, float, float]:
        """(dt, mean power, variance of the power, highest power) over ``t .. t + dt_s``."""
        dt_s = max(dt_s, 1e-9)
        k0, k1 = self._index(t), self._index(t + dt_s - 2e-6)
        p0, p1 = self._power[k0], self._power[k1]
        e0, e1 = t - self._edges[k0], t + dt_s - self._edges[k1]
        mean = (self._energy[k1] + p1 * e1 - self._energy[k0] - p0 * e0) / dt_s
        square = (self._square[k1] + p1 * p1 * e1 - self._square[k0] - p0 * p0 * e0) / dt_s
        return dt_s, mean, max(square - mean * mean, 0.0), max(self._power[k0:k1 + 1])

    def _index(self, t: float) -> int:
        """The piece that ``t`` falls in (one starting within a microsecond of it counts)."""
        return min(bisect.bisect_right(self._edges, t + 1e-6) - 1, len(self._power) - 1)


def _draw_states(mean: Array, cov: Array, rng: np.random.Generator, draws: int) -> Array:
    groups, n = mean.shape
    sym = 0.5 * (cov + np.swapaxes(cov, -1, -2)) + 1e-12 * np.eye(n)
    root = np.linalg.cholesky(sym)
    z = rng.standard_normal((draws, groups, n))
    z[0] = 0.0
    return mean[None] + np.einsum("gnm,dgm->dgn", root, z)


def reference_power_deadline_s(estimate: BatteryEstimate, *, base_power_w: float,
                               burst_power_w: float, burst_s: float, horizon_s: float,
                               resolution_s: float = 4.0, guess_s: float | None = None,
                               bracket_s: float = 12.0) -> float:
    """How long the pack can fly at ``base_power_w`` and still deliver ``burst_power_w`` for
    ``burst_s`` afterwards (the filter's mean state); inf if it still can after ``horizon_s``.

    Near empty, and sooner on a pack that lost a series cell, the power a pack can deliver falls
    off a cliff: an upwind leg or a landing that the energy left covers many times over can pull
    a cell to cut-off within seconds. The end of discharge under the mission's profile does not
    show that margin; this deadline does. A bisection to ``resolution_s``; given ``guess_s`` (the
    last assessment's answer, moved on by the time since) it first tries the ``bracket_s`` either
    side of it, which is where the answer is while nothing changes but the clock.
    """
    def survives(after_s: float) -> bool:
        profile = PowerProfile(durations_s=(after_s,), power_w=(base_power_w,),
                               tail_power_w=burst_power_w)
        eod = reference_predict_eod(estimate, profile, rng=np.random.default_rng(0), draws=1,
                          horizon_s=after_s + burst_s)
        return not eod.reached_cutoff or eod.time_left_s >= after_s + burst_s

    if not (math.isfinite(horizon_s) and horizon_s > 0):
        return math.inf
    lo = hi = None
    if guess_s is not None and math.isfinite(guess_s) and guess_s < horizon_s:
        low, high = max(guess_s - bracket_s, 0.0), min(guess_s + bracket_s, horizon_s)
        if not survives(high):
            if low == 0.0 or survives(low):
                lo, hi = low, high
    if lo is None or hi is None:
        if survives(horizon_s):
            return math.inf
        lo, hi = 0.0, float(horizon_s)
    if lo == 0.0 and not survives(0.0):
        return 0.0
    while hi - lo > resolution_s:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if survives(mid) else (lo, mid)
    return lo


@contextmanager
def reference_estimators() -> Iterator[None]:
    """Within the block, the health monitor predicts and searches with the reference."""
    saved = onboard.monitor.predict_eod, onboard.monitor.power_deadline_s
    onboard.monitor.predict_eod = reference_predict_eod  # type: ignore[assignment]
    onboard.monitor.power_deadline_s = reference_power_deadline_s
    try:
        yield
    finally:
        onboard.monitor.predict_eod, onboard.monitor.power_deadline_s = saved
