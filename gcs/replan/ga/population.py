"""Initial populations: Algorithm 1 (modification B) and the vanilla random initialisation."""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import NDArray

from gcs.replan.ga.evaluate import Masks, Space


def waypoint_values(space: Space, distance_floor_m: float) -> NDArray[np.float64]:
    """Algorithm 1 line 2: w_R / dist(T), with dist(T) floored (originals lie on T at 0 m)."""
    if space.dist_to_t_m is None:
        # No trajectory (classic OP instances): every waypoint is as close to T as can be resolved.
        return space.rewards / distance_floor_m
    return space.rewards / np.maximum(space.dist_to_t_m, distance_floor_m)


def _try_insert(space: Space, masks: Masks, used: NDArray[np.float64], kept: NDArray[np.int64],
                cols: NDArray[np.int64], active: NDArray[np.bool_]) -> None:
    """Insert column ``cols[p]`` into row p at its ordered place if the route stays within limits.

    Algorithm 1 line 18 checks "resources so far + this leg + back to goal"; with ordered masks the
    waypoint lands between its selected neighbours, so the exact change of the whole route is used.
    """
    p, m = masks.shape
    rows = np.arange(p)
    # The narrowest index type: these (p, m) passes are most of the fast start's time.
    idx = np.arange(m, dtype=np.int16 if m < np.iinfo(np.int16).max else np.int64)
    at = cols.astype(idx.dtype)[:, None]
    prev = np.where(masks & (idx < at), idx, idx.dtype.type(-1)).max(axis=1).astype(np.int64)
    nxt = np.where(masks & (idx > at), idx, idx.dtype.type(m)).min(axis=1).astype(np.int64)
    a = space.arcs
    new_used = used + a[prev + 1, cols] + a[cols + 1, nxt] - a[prev + 1, nxt]
    orig = space.is_original[cols]
    ok = (active & ~masks[rows, cols] & np.all(new_used <= space.limits, axis=1)
          & (kept + orig <= space.max_originals))
    masks[rows[ok], cols[ok]] = True
    used[ok] = new_used[ok]
    kept[ok] += orig[ok]


def fast_start_population(space: Space, size: int, distance_floor_m: float,
                          rng: np.random.Generator, *, stop_at_s: float | None = None) -> Masks:
    """Algorithm 1, vectorised across the population one insertion step at a time.

    Line 5: each candidate starts from a random subset of the remaining originals (size uniform in
    0..#originals), kept in order. Lines 7-22: every other waypoint is then drawn once, without
    replacement, with probability proportional to its value, and kept if the route still returns to
    the goal within limits. Sequential weighted draws without replacement are sampled at once as
    an ordering by Gumbel-perturbed log values.

    ``stop_at_s`` (time.perf_counter) ends the insertions early: every route is within the limits
    after every step, so the population is then the routes as far as they got (on 800 waypoints
    the whole of it takes a few tenths of a second, which a short deadline may not have).
    """
    m = space.m
    masks = np.zeros((size, m), dtype=bool)
    used = np.tile(space.arcs[0, m], (size, 1))
    kept = np.zeros(size, dtype=np.int64)
    if m == 0:
        return masks
    orig_cols = np.flatnonzero(space.is_original)
    if len(orig_cols):
        perm = orig_cols[np.argsort(rng.random((size, len(orig_cols))), axis=1)]
        n_seed = rng.integers(0, len(orig_cols) + 1, size=size)
        for t in range(len(orig_cols)):
            if _past(stop_at_s, t):
                return masks
            _try_insert(space, masks, used, kept, perm[:, t], n_seed > t)
    values = waypoint_values(space, distance_floor_m)
    with np.errstate(divide="ignore"):
        keys = np.log(values) + rng.gumbel(size=(size, m))
    order = np.argsort(-keys, axis=1, kind="stable")
    positive = values > 0
    for t in range(m):
        if _past(stop_at_s, t):
            break
        cols = order[:, t]
        _try_insert(space, masks, used, kept, cols, positive[cols])
    return masks


def _past(stop_at_s: float | None, step: int) -> bool:
    """Whether ``stop_at_s`` has passed, looked at every 8th step (a step is about 1 ms at most)."""
    return stop_at_s is not None and step % 8 == 0 and time.perf_counter() >= stop_at_s


def random_population(space: Space, size: int, rng: np.random.Generator) -> Masks:
    """Vanilla initialisation: a uniformly random number k of uniformly random waypoints.

    No repair: infeasible candidates stay, with fitness 0, so selection filters them out. Drawing k
    first (instead of fair coin flips) gives the small, feasible subsets a real share of the
    population; with coin flips nearly every candidate overruns the limits.
    """
    m = space.m
    k = rng.integers(0, m + 1, size=size)
    ranks = np.argsort(np.argsort(rng.random((size, m)), axis=1), axis=1)
    return ranks < k[:, None]
