"""Remaining useful life: when the pack reaches cut-off under the planned load.

The filter's per-group Gaussians are sampled (a small Monte Carlo, the mean always the first
draw) and each draw's groups are flown forward together through the power profile: the groups
carry one current, the one that delivers the planned power at the pack's sagging voltage, and a
draw ends when its weakest group falls to cut-off or the pack can no longer deliver the power.
The spread of the draws' end times is the uncertainty band.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from onboard.estimators.battery import CAP, EXTRA, RES, SOC, V1, BatteryEstimate
from onboard.estimators.cell_model import ocv_v

Array = NDArray[np.float64]
_SECONDS_PER_HOUR = 3600.0
# Coarse steps far from cut-off; fine ones (the profile's pieces, at most max_step_s) where a
# coarse step's highest power would bring a draw within GUARD_V (per group) of cut-off, or the
# step would end below GUARD_SOC. Against fine steps throughout, the mean
# end of discharge moves by -0.5 s median (1.8 s at most) over 573 assessments of six flights,
# at under half the cost; the 10 s fine step itself is about 9 s optimistic against 1 s steps.
COARSE_STEP_S = 60.0
GUARD_V = 0.25
GUARD_SOC = 0.06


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
    # Per group and draw, a group's draws side by side: (groups, draws).
    r0 = np.ascontiguousarray((cell.r0_ohm / live * r_scale).T)
    r1 = np.ascontiguousarray((cell.r1_ohm / live * r_scale).T)
    extra = np.ascontiguousarray(x[..., EXTRA].T)
    hidden = bool(np.any(extra != 0.0))  # an unsensed draw: its terms, else skip them
    soc, v1 = np.ascontiguousarray(x[..., SOC].T), np.ascontiguousarray(x[..., V1].T)
    load = _Load(profile, horizon_s)
    soc_per_as = np.ascontiguousarray((1.0 / (_SECONDS_PER_HOUR * cap_ah)).T)
    gain, rate, cutoff, tau = cell.low_soc_gain, cell.low_soc_rate, cell.cutoff_v, cell.tau1_s
    end_s = np.full(draws, np.nan)
    alive = np.ones(draws, dtype=bool)

    def resistance(soc: Array) -> Array:
        return r0 * (1.0 + gain * np.exp(-rate * np.maximum(soc, -0.05)))

    margin = np.minimum.reduce(ocv_v(soc) - extra * resistance(soc) - v1 - cutoff, axis=0)
    t, fine_until = 0.0, 0.0
    i_last: Array = np.zeros(draws)
    tail_s = min(load.tail_start_s, horizon_s)
    # A draw that has ended is flown on but never read again (its row may go to any value):
    # the decisions look at the live draws only, which is every draw until the first one ends.
    every = True
    steps: dict[float, tuple[float, float, Array, Array]] = {}  # per step length
    with np.errstate(all="ignore"):
        while t < tail_s - 1e-6:
            fine = t < fine_until - 1e-6
            if fine:
                dt, p, spread, p_peak = load.piece(t, min(max_step_s, tail_s - t))
            else:
                dt, p, spread, p_peak = load.span(t, min(coarse_step_s, tail_s - t))
            if dt not in steps:
                k = math.exp(-dt / tau)
                steps[dt] = (k, 1.0 - k, r1 * (1.0 - k), dt * soc_per_as)
            keep, lose, r1_lose, dt_soc = steps[dt]
            # A coarse step sees the cell half way through it (at the last step's current).
            at = soc if fine else soc - (0.5 * dt) * i_last * soc_per_as
            z, free, a, b = _balance(at, v1, keep, r1_lose, resistance, extra, hidden)
            aa, b4 = a * a, 4.0 * b
            disc = aa - b4 * p
            if fine:
                collapsed = disc <= 0.0
                i_load = 2.0 * p / (a + np.sqrt(np.maximum(disc, 0.0)))
                any_collapsed = bool(np.count_nonzero(collapsed))
                if any_collapsed:
                    i_load = np.where(collapsed, a / (2.0 * b), i_load)
            else:
                # Reject the span (fly it in fine steps) near cut-off: at its highest power any
                # draw within GUARD_V of cut-off or unable to deliver, or a group below GUARD_SOC.
                disc_peak = aa - b4 * p_peak
                short = np.minimum(disc_peak, disc) <= 0.0
                if np.count_nonzero(short if every else short & alive):
                    fine_until = t + dt
                    continue
                i_peak = 2.0 * p_peak / (a + np.sqrt(np.maximum(disc_peak, 0.0)))
                peak_margin = np.minimum.reduce(free - i_peak * z, axis=0) - cutoff
                root = np.sqrt(np.maximum(disc, 1e-12))
                # The span's mean current for a power that varies within it (second order).
                i_load = 2.0 * p / (a + root)
                if spread != 0.0:
                    i_load = i_load + b * spread / root**3
                i = i_load + extra if hidden else i_load
                new_soc = soc - i * dt_soc
                if every:
                    near = (np.count_nonzero(peak_margin < GUARD_V)
                            or new_soc.min() < GUARD_SOC)
                else:
                    near = (np.count_nonzero((peak_margin < GUARD_V) & alive)
                            or new_soc[:, alive].min() < GUARD_SOC)
                if near:
                    fine_until = t + dt
                    continue
                soc, i_last = new_soc, i
                v1 = v1 * keep + i * r1 * lose
                margin = np.minimum.reduce(free - i_load * z, axis=0) - cutoff
                t += dt
                continue
            i = i_load + extra if hidden else i_load
            new_margin = np.minimum.reduce(free - i_load * z, axis=0) - cutoff
            soc = soc - i * dt_soc
            v1 = v1 * keep + i * r1 * lose
            ending = new_margin <= 0.0
            if any_collapsed:
                ending |= collapsed
            if not every:
                ending &= alive
            if np.count_nonzero(ending):
                end_s = _ended(end_s, ending, t, dt, margin, new_margin, collapsed)
                alive &= ~ending
                every = False
            i_last = i
            margin = new_margin
            t += dt
            if not every and not np.count_nonzero(alive):
                break
        # The tail's constant power: each draw on its own clock, coarse until it nears cut-off.
        clock = np.full(draws, t)
        fine = np.zeros(draws, dtype=bool)
        coarse = alive.copy()  # live and not yet refined
        p = profile.tail_power_w
        p2, p4 = 2.0 * p, 4.0 * p
        last_s = horizon_s - 1e-6
        # Both step lengths' decay, from the same exp as a mixed step's (one value per length).
        both_s = np.array([max_step_s, coarse_step_s])
        keep_both = np.exp(-both_s / tau)
        while np.count_nonzero(alive):
            if float((horizon_s - clock).min()) >= coarse_step_s:  # no step cut by the horizon
                dt = np.where(fine, both_s[0], both_s[1])
                keep = np.where(fine, keep_both[0], keep_both[1])
            else:
                dt = np.maximum(np.minimum(np.where(fine, max_step_s, coarse_step_s),
                                           horizon_s - clock), 1e-9)
                keep = np.exp(-dt / tau)
            lose = 1.0 - keep
            at = soc - np.where(fine, 0.0, 0.5 * dt) * i_last * soc_per_as
            z, free, a, b = _balance(at, v1, keep, r1 * lose, resistance, extra, hidden)
            disc = a * a - b * p4  # (4 b) p: the factor 4 is exact either way
            collapsed = disc <= 0.0
            i_load = p2 / (a + np.sqrt(np.maximum(disc, 0.0)))
            any_collapsed = bool(np.count_nonzero(collapsed))
            if any_collapsed:
                i_load = np.where(collapsed, a / (2.0 * b), i_load)
            i = i_load + extra if hidden else i_load
            new_margin = np.minimum.reduce(free - i_load * z, axis=0) - cutoff
            new_soc = soc - i * (dt * soc_per_as)
            near = (new_margin < GUARD_V) | (np.minimum.reduce(new_soc, axis=0) < GUARD_SOC)
            if any_collapsed:
                near |= collapsed
            refine = near & coarse
            new_v1 = v1 * keep + i * r1 * lose
            if np.count_nonzero(refine):
                fine |= refine
                coarse &= ~refine
                take = alive & ~refine
                soc = np.where(refine, soc, new_soc)
                i_last = np.where(refine, i_last, i)
                v1 = np.where(refine, v1, new_v1)
                new_margin = np.where(refine, margin, new_margin)
            else:
                take = alive
                soc, i_last, v1 = new_soc, i, new_v1
            ending = new_margin <= 0.0
            if any_collapsed:
                ending |= collapsed
            ending &= take
            if np.count_nonzero(ending):
                end_s = _ended(end_s, ending, clock, dt, margin, new_margin, collapsed)
                alive &= ~ending
            margin = new_margin
            clock = np.where(take, clock + dt, clock)
            alive &= clock < last_s
            coarse &= alive
    reached = bool(np.isfinite(end_s[0]))
    end_s = np.where(np.isfinite(end_s), end_s, clock)
    energy_wh = load.energy_j(end_s) / _SECONDS_PER_HOUR
    p05, p95 = np.percentile(end_s, [5.0, 95.0])
    return EodPrediction(
        now_s=estimate.time_s, eod_s=estimate.time_s + float(end_s[0]),
        time_left_s=float(end_s[0]), time_left_std_s=float(np.std(end_s)),
        time_left_p05_s=float(p05), time_left_p95_s=float(p95),
        energy_left_wh=float(energy_wh[0]), energy_left_std_wh=float(np.std(energy_wh)),
        reached_cutoff=reached,
    )


def _balance(at: Array, v1: Array, keep: Array | float, r1_lose: Array,
             resistance: Callable[[Array], Array], extra: Array, hidden: bool
             ) -> tuple[Array, Array, Array, Array]:
    """(z, free, a, b) of a step: each group's impedance over it (resistance at ``at`` plus the
    R-C pair's share) and its voltage before the load (open circuit less the R-C pair's kept
    charge, and the unsensed draw's drop when there is one), and both summed over the groups:
    the load current ``i`` then solves ``a i - b i^2 = p``."""
    z = resistance(at) + r1_lose
    free = ocv_v(at) - v1 * keep
    if hidden:
        free -= extra * z
    return z, free, _group_sum(free), _group_sum(z)


def _group_sum(x: Array) -> Array:
    """Each draw's sum over its groups (``x`` is (groups, draws)), added in the order numpy's
    ``add.reduce`` adds a row: one by one below 8 terms, else in 8 running sums (pairwise)."""
    g = x.shape[0]
    if g < 8:
        return np.add.reduce(x, axis=0)
    if g > 128:
        return np.add.reduce(np.ascontiguousarray(x.T), axis=1)
    r = [x[j].copy() for j in range(8)]
    k = 8
    while k < g - g % 8:
        for j in range(8):
            r[j] += x[k + j]
        k += 8
    out = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    for j in range(k, g):
        out = out + x[j]
    return out


def _ended(end_s: Array, ending: Array, t: float | Array, dt: float | Array, margin: Array,
           new_margin: Array, collapsed: Array) -> Array:
    """The end times of the draws ``ending`` this step: where the margin met cut-off within it
    (linearly), or its start where the pack could no longer deliver the power."""
    drop = margin - new_margin
    frac = np.where(drop > 0.0,
                    np.clip(margin / np.where(drop > 0.0, drop, 1.0), 0.0, 1.0), 1.0)
    frac = np.where(collapsed, 0.0, frac)
    return np.where(ending, t + frac * dt, end_s)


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


def power_deadline_s(estimate: BatteryEstimate, *, base_power_w: float, burst_power_w: float,
                     burst_s: float, horizon_s: float, resolution_s: float = 4.0,
                     guess_s: float | None = None, bracket_s: float = 12.0) -> float:
    """How long the pack can fly at ``base_power_w`` and still deliver ``burst_power_w`` for
    ``burst_s`` afterwards (the filter's mean state); inf if it still can after ``horizon_s``.

    Near empty, and sooner on a pack that lost a series cell, the power a pack can deliver falls
    off a cliff: an upwind leg or a landing that the energy left covers many times over can pull
    a cell to cut-off within seconds. The end of discharge under the mission's profile does not
    show that margin; this deadline does. A bisection to ``resolution_s``; given ``guess_s`` (the
    last assessment's answer, moved on by the time since) it first tries the ``bracket_s`` either
    side of it, which is where the answer is while nothing changes but the clock.

    Each trial start ``after_s`` is the mean draw of ``predict_eod`` flown through
    ``after_s`` at the base power, then the burst, to ``after_s + burst_s``, step for step as
    ``predict_eod`` flies it. The trials share the flight at the base power until their own
    start cuts a step short, so that flight is flown once (``_BaseFlight``) and every trial
    only from there (``_fly_trials``, all at once); the bisection's next levels are tried
    together ahead of need (``_midpoints``), so the search costs a few batches, not a flight
    per trial.
    """
    if not (math.isfinite(horizon_s) and horizon_s > 0):
        return math.inf
    search = _DeadlineSearch(estimate, base_power_w=base_power_w, burst_power_w=burst_power_w,
                             burst_s=burst_s)
    lo = hi = None
    if guess_s is not None and math.isfinite(guess_s) and guess_s < horizon_s:
        low, high = max(guess_s - bracket_s, 0.0), min(guess_s + bracket_s, horizon_s)
        search.try_ahead([high, low, 0.0, *_midpoints(low, high, resolution_s, _BRACKET_LEVELS)])
        if not search.survives(high) and (low == 0.0 or search.survives(low)):
            lo, hi = low, high
    if lo is None or hi is None:
        search.try_ahead([horizon_s, 0.0,
                          *_midpoints(0.0, horizon_s, resolution_s, _FIRST_LEVELS)])
        if search.survives(horizon_s):
            return math.inf
        lo, hi = 0.0, float(horizon_s)
    if lo == 0.0 and not search.survives(0.0):
        return 0.0
    while hi - lo > resolution_s:
        mid = 0.5 * (lo + hi)
        if not search.tried(mid):
            search.try_ahead(_midpoints(lo, hi, resolution_s, _NEXT_LEVELS))
        lo, hi = (mid, hi) if search.survives(mid) else (lo, mid)
    return lo


# How many levels of the bisection one batch tries ahead: all of a bracket's (24 s wide at 4 s
# resolution: 3 levels, 7 trials), and the full search's in 4 + 5 levels (15 and 31 trials).
_BRACKET_LEVELS = 4
_FIRST_LEVELS = 4
_NEXT_LEVELS = 5


def _midpoints(lo: float, hi: float, resolution_s: float, levels: int) -> list[float]:
    """Every midpoint the bisection of ``lo .. hi`` can ask for in its next ``levels`` steps,
    computed as it computes them (so a trial's start is the very float it will ask about)."""
    if levels == 0 or not hi - lo > resolution_s:
        return []
    mid = 0.5 * (lo + hi)
    return [mid, *_midpoints(lo, mid, resolution_s, levels - 1),
            *_midpoints(mid, hi, resolution_s, levels - 1)]


class _MeanPack:
    """The filter's mean state as ``predict_eod``'s first draw sees it: one row of arrays, and
    the same numbers as plain floats per group for the flight at the base power."""

    def __init__(self, estimate: BatteryEstimate) -> None:
        act = np.array(estimate.active)
        x = estimate.mean[act][None] + 0.0  # (1, groups, 5), as a draw of no deviation
        cell = estimate.cell
        live = np.array(estimate.parallel_live, dtype=np.float64)[act][None, :]
        cap_ah = live * cell.capacity_ah * np.maximum(x[..., CAP], 0.2)
        r_scale = np.maximum(x[..., RES], 0.2)
        self.r0 = cell.r0_ohm / live * r_scale
        self.r1 = cell.r1_ohm / live * r_scale
        self.extra = x[..., EXTRA]
        self.hidden = bool(np.any(self.extra != 0.0))
        self.soc, self.v1 = x[..., SOC].copy(), x[..., V1].copy()
        self.soc_per_as = 1.0 / (_SECONDS_PER_HOUR * cap_ah)
        self.gain, self.rate = cell.low_soc_gain, cell.low_soc_rate
        self.cutoff, self.tau = cell.cutoff_v, cell.tau1_s
        self.groups = self.soc.shape[1]

    def resistance(self, soc: Array) -> Array:
        return self.r0 * (1.0 + self.gain * np.exp(-self.rate * np.maximum(soc, -0.05)))


def _row_sum(values: list[float]) -> float:
    """A row's sum as numpy's ``add.reduce`` forms it (in order below 8 terms)."""
    if len(values) >= 8:
        return float(np.add.reduce(np.array(values)))
    total = values[0]
    for v in values[1:]:
        total = total + v
    return total


@dataclass(frozen=True, slots=True)
class _Point:
    """The state at the start of one step of the flight at the base power (per group)."""

    t: float
    fine_until: float
    soc: list[float]
    v1: list[float]
    i_last: list[float]
    margin: float

    def step_s(self, max_step_s: float, coarse_step_s: float) -> float:
        return max_step_s if self.t < self.fine_until - 1e-6 else coarse_step_s


class _BaseFlight:
    """The mean draw at the base power with no end to it: ``predict_eod``'s piece loop (one
    draw, one piece), each step's start kept. A trial starting its burst at ``after_s`` flies
    the same steps as long as ``after_s`` does not cut one short.

    One draw's few groups: plain floats, each operation the one ``predict_eod`` applies to its
    rows (numpy's own exp, pow and interpolation), so every step lands on the same numbers."""

    def __init__(self, pack: _MeanPack, base_power_w: float, *, max_step_s: float,
                 coarse_step_s: float) -> None:
        self._p = base_power_w
        self._fine_s, self._coarse_s = max_step_s, coarse_step_s
        self._r0, self._r1 = pack.r0[0].tolist(), pack.r1[0].tolist()
        self._extra = pack.extra[0].tolist()
        self._hidden = pack.hidden
        self._spa = pack.soc_per_as[0].tolist()
        self._gain, self._rate = pack.gain, pack.rate
        self._cutoff, self._tau = pack.cutoff, pack.tau
        soc, v1 = pack.soc[0].tolist(), pack.v1[0].tolist()
        ocv = ocv_v(soc).tolist()
        r = self._resistance(soc)
        margin = min(o - e * rr - w - pack.cutoff
                     for o, e, rr, w in zip(ocv, self._extra, r, v1, strict=True))
        self.points = [_Point(t=0.0, fine_until=0.0, soc=soc, v1=v1,
                              i_last=[0.0] * len(soc), margin=margin)]
        self.ended = False  # the base power alone took the draw to cut-off
        self._steps: dict[float, tuple[float, float, list[float], list[float]]] = {}

    def _resistance(self, soc: list[float]) -> list[float]:
        rate = -self._rate
        grow = np.exp([rate * max(s, -0.05) for s in soc]).tolist()
        return [r0 * (1.0 + self._gain * g) for r0, g in zip(self._r0, grow, strict=True)]

    def _step(self, dt: float) -> tuple[float, float, list[float], list[float]]:
        """(keep, 1 - keep, r1 (1 - keep), dt soc_per_as) for a step of ``dt``."""
        if dt not in self._steps:
            keep = math.exp(-dt / self._tau)
            self._steps[dt] = (keep, 1.0 - keep, [r1 * (1.0 - keep) for r1 in self._r1],
                               [dt * spa for spa in self._spa])
        return self._steps[dt]

    def _balance(self, at: list[float], v1: list[float], keep: float, r1_lose: list[float]
                 ) -> tuple[list[float], list[float], float, float]:
        """(z, free, a, b): the groups' impedance and open voltage over the step, summed."""
        z = [r + q for r, q in zip(self._resistance(at), r1_lose, strict=True)]
        ocv = ocv_v(at).tolist()
        free = [o - w * keep for o, w in zip(ocv, v1, strict=True)]
        if self._hidden:
            free = [f - e * zz for f, e, zz in zip(free, self._extra, z, strict=True)]
        return z, free, _row_sum(free), _row_sum(z)

    def extend(self, until_s: float) -> None:
        """Fly on until a step starts at or after ``until_s`` (or the draw ends)."""
        p, cutoff, hidden, extra = self._p, self._cutoff, self._hidden, self._extra
        while not self.ended and self.points[-1].t < until_s:
            x = self.points[-1]
            t, soc, v1 = x.t, x.soc, x.v1
            if t < x.fine_until - 1e-6:
                dt = max(self._fine_s, 1e-9)
                keep, lose, r1_lose, dt_soc = self._step(dt)
                z, free, a, b = self._balance(soc, v1, keep, r1_lose)
                disc = a * a - 4.0 * b * p
                collapsed = disc <= 0.0
                i_load = a / (2.0 * b) if collapsed else 2.0 * p / (a + math.sqrt(disc))
                new_margin = min(f - i_load * zz for f, zz in zip(free, z, strict=True)) - cutoff
                if new_margin <= 0.0 or collapsed:
                    self.ended = True
                    return
                i = [i_load + e for e in extra] if hidden else [i_load] * len(soc)
                self.points.append(_Point(
                    t=t + dt, fine_until=x.fine_until,
                    soc=[s - ii * d for s, ii, d in zip(soc, i, dt_soc, strict=True)],
                    v1=[w * keep + ii * r1 * lose for w, ii, r1 in zip(v1, i, self._r1,
                                                                       strict=True)],
                    i_last=i, margin=new_margin))
                continue
            dt = max(self._coarse_s, 1e-9)
            # The span's mean power and spread as _Load.span computes them for one piece.
            mean = (p * (t + dt) - p * t) / dt
            square = (p * p * (t + dt) - p * p * t) / dt
            spread = max(square - mean * mean, 0.0)
            keep, lose, r1_lose, dt_soc = self._step(dt)
            half = 0.5 * dt
            at = [s - half * il * spa for s, il, spa in zip(soc, x.i_last, self._spa,
                                                             strict=True)]
            z, free, a, b = self._balance(at, v1, keep, r1_lose)
            aa, b4 = a * a, 4.0 * b
            disc = aa - b4 * mean
            disc_peak = aa - b4 * p
            accepted = disc_peak > 0.0 and disc > 0.0
            if accepted:
                i_peak = 2.0 * p / (a + math.sqrt(disc_peak))
                peak_margin = min(f - i_peak * zz for f, zz in zip(free, z, strict=True)) - cutoff
                root = math.sqrt(max(disc, 1e-12))
                i_load = 2.0 * mean / (a + root)
                if spread != 0.0:
                    i_load = i_load + b * spread / float(np.power(np.array([root]), 3)[0])
                i = [i_load + e for e in extra] if hidden else [i_load] * len(soc)
                new_soc = [s - ii * d for s, ii, d in zip(soc, i, dt_soc, strict=True)]
                accepted = not (peak_margin < GUARD_V or min(new_soc) < GUARD_SOC)
            if not accepted:
                self.points.append(_Point(t=t, fine_until=t + dt, soc=soc, v1=v1,
                                          i_last=x.i_last, margin=x.margin))
                continue
            self.points.append(_Point(
                t=t + dt, fine_until=x.fine_until, soc=new_soc,
                v1=[w * keep + ii * r1 * lose for w, ii, r1 in zip(v1, i, self._r1, strict=True)],
                i_last=i,
                margin=min(f - i_load * zz for f, zz in zip(free, z, strict=True)) - cutoff))


class _DeadlineSearch:
    """Which burst starts the pack survives, tried in batches and remembered."""

    def __init__(self, estimate: BatteryEstimate, *, base_power_w: float, burst_power_w: float,
                 burst_s: float, max_step_s: float = 10.0,
                 coarse_step_s: float = COARSE_STEP_S) -> None:
        self._pack = _MeanPack(estimate)
        self._base = _BaseFlight(self._pack, base_power_w, max_step_s=max_step_s,
                                 coarse_step_s=coarse_step_s)
        self._base_w, self._burst_w, self._burst_s = base_power_w, burst_power_w, burst_s
        self._fine_s, self._coarse_s = max_step_s, coarse_step_s
        self._known: dict[float, bool] = {}

    def tried(self, after_s: float) -> bool:
        return after_s in self._known

    def survives(self, after_s: float) -> bool:
        if after_s not in self._known:
            self.try_ahead([after_s])
        return self._known[after_s]

    def try_ahead(self, starts: list[float]) -> None:
        """Fly every start not yet tried, in one batch."""
        todo = sorted({float(s) for s in starts} - self._known.keys())
        if not todo:
            return
        self._base.extend(max(todo))
        points = self._base.points
        begin: list[int] = []
        fly: list[float] = []
        for after_s in todo:
            # The first step that this start cuts short (or that begins at or after it).
            k = next((j for j, x in enumerate(points)
                      if after_s - x.t < x.step_s(self._fine_s, self._coarse_s)), None)
            if k is None:  # the base flight ended before this start: so does the trial's
                self._known[after_s] = False
            else:
                begin.append(k)
                fly.append(after_s)
        if fly:
            ok = _fly_trials(self._pack, points, begin, np.array(fly),
                             base_power_w=self._base_w, burst_power_w=self._burst_w,
                             burst_s=self._burst_s, max_step_s=self._fine_s,
                             coarse_step_s=self._coarse_s)
            self._known.update(zip(fly, (bool(v) for v in ok), strict=True))


def _fly_trials(pack: _MeanPack, points: list[_Point], begin: list[int], after_s: Array, *,
                base_power_w: float, burst_power_w: float, burst_s: float, max_step_s: float,
                coarse_step_s: float) -> NDArray[np.bool_]:
    """Whether each trial still delivers the burst: ``predict_eod`` with one draw through the
    profile (``after_s`` at the base power, then the burst) to ``after_s + burst_s``, every trial
    on its own clock from the base flight's point ``begin`` (the step its start cuts short), all
    of them at once (groups by trials).

    A trial whose first, shortened, coarse step is rejected where the base flight's full one was
    too flies the same fine steps as the base flight up to its start: it picks the base flight
    up again at its last fine step before the start instead of flying them itself."""
    n = len(begin)
    starts = [points[k] for k in begin]
    t = np.array([x.t for x in starts])
    fine_until = np.array([x.fine_until for x in starts])
    soc = np.array([x.soc for x in starts]).T.copy()
    v1 = np.array([x.v1 for x in starts]).T.copy()
    i_last = np.array([x.i_last for x in starts]).T.copy()
    margin = np.array([x.margin for x in starts])
    r0, r1, extra, spa = pack.r0.T, pack.r1.T, pack.extra.T, pack.soc_per_as.T  # (groups, 1)
    gain, rate, cutoff, tau = pack.gain, pack.rate, pack.cutoff, pack.tau
    hidden = pack.hidden
    alive = np.ones(n, dtype=bool)
    failed = np.zeros(n, dtype=bool)  # ended on a step shared with the base flight
    end_s = np.full(n, np.nan)
    p = base_power_w

    def resistance(soc: Array) -> Array:
        return r0 * (1.0 + gain * np.exp(-rate * np.maximum(soc, -0.05)))

    with np.errstate(all="ignore"):  # trials that are done fly on unread
        # The rest of the piece at the base power (predict_eod's piece loop, one draw each).
        first = True
        while True:
            piece = alive & (t < after_s - 1e-6)
            if not np.count_nonzero(piece):
                break
            fine = piece & (t < fine_until - 1e-6)
            coarse = piece & ~fine
            dt = np.maximum(np.minimum(np.where(fine, max_step_s, coarse_step_s), after_s - t),
                            1e-9)
            # predict_eod's piece loop takes math.exp of its scalar step.
            keep = np.ones(n)
            keep[piece] = [math.exp(v) for v in (-dt[piece] / tau).tolist()]
            lose = 1.0 - keep
            any_coarse = bool(np.count_nonzero(coarse))
            at = soc - (np.where(coarse, 0.5 * dt, 0.0) * i_last) * spa if any_coarse else soc
            z, free, a, b = _balance(at, v1, keep, r1 * lose, resistance, extra, hidden)
            aa, b4 = a * a, 4.0 * b
            if any_coarse:
                # The piece's span (one power: its spread is rounding), as _Load.span has it.
                mean = (p * (t + dt) - p * t) / dt
                square = (p * p * (t + dt) - p * p * t) / dt
                spread = np.maximum(square - mean * mean, 0.0)
                power = np.where(coarse, mean, p)
            else:
                power = p
            disc = aa - b4 * power
            collapsed = disc <= 0.0
            i_load = np.where(collapsed, a / (2.0 * b),
                              2.0 * power / (a + np.sqrt(np.maximum(disc, 0.0))))
            reject = np.zeros(n, dtype=bool)
            if any_coarse:
                # A coarse step is rejected near cut-off at the piece's power.
                disc_peak = aa - b4 * p
                i_peak = 2.0 * p / (a + np.sqrt(np.maximum(disc_peak, 0.0)))
                peak_margin = np.minimum.reduce(free - i_peak * z, axis=0) - cutoff
                root = np.sqrt(np.maximum(disc, 1e-12))
                i_load = np.where(coarse, 2.0 * power / (a + root) + b * spread / root**3, i_load)
            i = i_load + extra if hidden else np.broadcast_to(i_load, soc.shape)
            new_soc = soc - i * (dt * spa)
            new_margin = np.minimum.reduce(free - i_load * z, axis=0) - cutoff
            if any_coarse:
                reject = coarse & ((disc_peak <= 0.0) | (disc <= 0.0) | (peak_margin < GUARD_V)
                                   | (np.minimum.reduce(new_soc, axis=0) < GUARD_SOC))
                fine_until = np.where(reject, t + dt, fine_until)
            take = piece & ~reject
            ending = take & fine & ((new_margin <= 0.0) | collapsed)
            if np.count_nonzero(ending):
                end_s = _ended(end_s, ending, t, dt, margin, new_margin, collapsed)
                alive &= ~ending
            soc = np.where(take, new_soc, soc)
            v1 = np.where(take, v1 * keep + i * r1 * lose, v1)
            i_last = np.where(take, i, i_last)
            margin = np.where(take, new_margin, margin)
            t = np.where(take, t + dt, t)
            if first:
                for j in np.flatnonzero(reject).tolist():
                    rejoin = _rejoin(points, begin[j], float(after_s[j]), max_step_s,
                                     coarse_step_s)
                    if rejoin is None:
                        continue
                    if rejoin < 0:
                        failed[j], alive[j] = True, False
                        continue
                    x = points[rejoin]
                    t[j], margin[j] = x.t, x.margin
                    soc[:, j], v1[:, j], i_last[:, j] = x.soc, x.v1, x.i_last
                first = False
        # The burst: each trial on its own clock, coarse until it nears cut-off.
        horizon = after_s + burst_s
        last_s = horizon - 1e-6
        fine = np.zeros(n, dtype=bool)
        p = burst_power_w
        while np.count_nonzero(alive):
            dt = np.maximum(np.minimum(np.where(fine, max_step_s, coarse_step_s), horizon - t),
                            1e-9)
            keep = np.exp(-dt / tau)
            lose = 1.0 - keep
            at = soc - np.where(fine, 0.0, 0.5 * dt) * i_last * spa
            z, free, a, b = _balance(at, v1, keep, r1 * lose, resistance, extra, hidden)
            disc = a * a - 4.0 * b * p
            collapsed = disc <= 0.0
            i_load = np.where(collapsed, a / (2.0 * b),
                              2.0 * p / (a + np.sqrt(np.maximum(disc, 0.0))))
            i = i_load + extra if hidden else np.broadcast_to(i_load, soc.shape)
            new_margin = np.minimum.reduce(free - i_load * z, axis=0) - cutoff
            new_soc = soc - i * (dt * spa)
            refine = alive & ~fine & (collapsed | (new_margin < GUARD_V)
                                      | (np.minimum.reduce(new_soc, axis=0) < GUARD_SOC))
            fine |= refine
            take = alive & ~refine
            ending = take & ((new_margin <= 0.0) | collapsed)
            if np.count_nonzero(ending):
                end_s = _ended(end_s, ending, t, dt, margin, new_margin, collapsed)
                alive &= ~ending
            soc = np.where(take, new_soc, soc)
            i_last = np.where(take, i, i_last)
            v1 = np.where(take, v1 * keep + i * r1 * lose, v1)
            margin = np.where(take, new_margin, margin)
            t = np.where(take, t + dt, t)
            alive &= t < last_s
    return ~failed & (~np.isfinite(end_s) | (end_s >= horizon))


def _rejoin(points: list[_Point], k: int, after_s: float, max_step_s: float,
            coarse_step_s: float) -> int | None:
    """Where a trial whose first coarse step (from base point ``k``) was rejected picks the base
    flight up again: the base flight's last fine step before ``after_s``, if the base flight
    rejected its full step there too (else None: the trial flies on by itself); -1 if the base
    flight ended on one of the fine steps the trial shares."""
    if k + 1 >= len(points) or points[k + 1].t != points[k].t:
        return None
    for m in range(k + 1, len(points)):
        if after_s - points[m].t < points[m].step_s(max_step_s, coarse_step_s):
            return m
    return -1
