"""Beam search over the trajectory order: a dynamic programme that keeps a few partial routes.

An ordered plan visits a subset of the candidates in column order, so the plans form paths in a
DAG (start -> columns in increasing order -> goal) and the best plan is a resource-constrained
longest path there. The search walks the columns in order. A label is a partial route from the
start ending at some column: its three resources, its reward, its originals, its parent label.
Every label of the ``window`` columns before j (and the start, while j is within the window) is
extended to column j; an extension is kept only if going straight on to the goal still fits
every limit, so every label is the head of a feasible plan and the search can stop at any column
with a plan in hand.

The extensions to column j are spread over ``bins`` equal bands of the utilisation of that
straight-home plan (the share of its tightest limit used) and the ``per_bin`` most rewarding of
each band are kept, the less utilised first among equals: a beam that keeps cheap partial
routes as well as rewarding ones, since a cheap one can still gather more later. The work per
column is the number of labels it extends: O(m bins per_bin) without a window, so the whole
search is O(m^2 bins per_bin), and O(window bins per_bin) with one. A window drops only plans
that skip more than ``window`` columns in a row: on a long mission's order the next waypoint
of a good plan lies a few dozen columns on at most.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs.replan.ga.evaluate import Masks, Space


@dataclass(frozen=True, slots=True, kw_only=True)
class BeamParams:
    """The beam's width: ``bins`` utilisation bands of ``per_bin`` labels each, per column."""

    bins: int = 64
    per_bin: int = 8
    window: int | None = None  # columns a label may skip to its next; None: any number

    def __post_init__(self) -> None:
        for name in ("bins", "per_bin", "window"):
            value = getattr(self, name)
            if name == "window" and value is None:
                continue
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")


@dataclass(slots=True)
class _Labels:
    """Partial routes in creation order; label 0 is the empty route at the start."""

    row: NDArray[np.int64]  # the arcs row of the route's last node: 0 start, 1 + j column j
    used: NDArray[np.float64]  # (3, n) resources from the start to that node
    reward: NDArray[np.float64]
    originals: NDArray[np.int64]
    parent: NDArray[np.int64]
    n: int = 1

    @staticmethod
    def empty(capacity: int) -> _Labels:
        return _Labels(row=np.zeros(capacity, np.int64), used=np.zeros((3, capacity)),
                       reward=np.zeros(capacity), originals=np.zeros(capacity, np.int64),
                       parent=np.full(capacity, -1, np.int64))

    def mask(self, label: int, m: int) -> Masks:
        out = np.zeros(m, dtype=bool)
        while label > 0:
            out[self.row[label] - 1] = True
            label = int(self.parent[label])
        return out


def beam_search(space: Space, *, params: BeamParams = BeamParams(),
                keep: int = 16, stop_at_s: float | None = None) -> Masks:
    """Up to ``keep`` distinct feasible plans, best first (reward, then the least utilised).

    ``stop_at_s`` (time.perf_counter) ends the walk early: the plans are then the best heads
    found so far, each finished by the leg straight to the goal. Deterministic: no randomness,
    and the same columns reached give the same plans.
    """
    m = space.m
    # Per resource, contiguous: leg (row, column) and the leg from each column to the goal.
    legs = np.ascontiguousarray(np.moveaxis(space.arcs, -1, 0))  # (3, m + 1, m + 1)
    limits, scale = space.limits.tolist(), space.limit_scale.tolist()
    rewards, is_original = space.rewards, space.is_original
    bins, per_bin, window = params.bins, params.per_bin, params.window
    span = float(np.abs(rewards).sum()) + 1.0  # one band's keys never reach the next band's
    labels = _Labels.empty(1 + m * bins * per_bin)
    # Labels are made column by column: column j's are labels[first[j]:first[j + 1]].
    first = np.zeros(m + 1, np.int64)
    for j in range(m):
        first[j] = labels.n
        if stop_at_s is not None and time.perf_counter() >= stop_at_s:
            break
        n = labels.n
        lo = 0 if window is None or j < window else int(first[j - window])
        row = labels.row[lo:n]
        used = [labels.used[k, lo:n] + legs[k, :, j][row] for k in range(3)]
        done = [used[k] + legs[k, j + 1, m] for k in range(3)]
        fits = (done[0] <= limits[0]) & (done[1] <= limits[1]) & (done[2] <= limits[2])
        if is_original[j]:
            fits &= labels.originals[lo:n] < space.max_originals
        ok = np.flatnonzero(fits)
        if len(ok) == 0:
            continue
        utilisation = np.maximum(np.maximum(done[0][ok] * (bins / scale[0]),
                                            done[1][ok] * (bins / scale[1])),
                                 done[2][ok] * (bins / scale[2]))
        band = np.minimum(utilisation.astype(np.int64), bins - 1)
        key = band * span - labels.reward[lo:n][ok] + 0.5 * (utilisation - band)
        order = np.argsort(key, kind="stable")
        sorted_band = band[order]
        starts = np.flatnonzero(np.r_[True, sorted_band[1:] != sorted_band[:-1]])
        rank = np.arange(len(order)) - np.repeat(starts, np.diff(np.r_[starts, len(order)]))
        picked = ok[order[rank < per_bin]]  # into the extended labels
        chosen = picked + lo  # into all labels
        new = slice(n, n + len(chosen))
        labels.row[new] = j + 1
        for k in range(3):
            labels.used[k, new] = used[k][picked]
        labels.reward[new] = labels.reward[chosen] + rewards[j]
        labels.originals[new] = labels.originals[chosen] + is_original[j]
        labels.parent[new] = chosen
        labels.n = n + len(chosen)
    return _best_plans(space, labels, keep)


def _best_plans(space: Space, labels: _Labels, keep: int) -> Masks:
    m, n = space.m, labels.n
    total = labels.used[:, :n].T + space.arcs[:, m][labels.row[:n]]
    ok = np.flatnonzero(np.all(total <= space.limits, axis=1)
                        & (labels.originals[:n] <= space.max_originals))
    utilisation = np.max(total[ok] / space.limit_scale, axis=1)
    ranked = ok[np.lexsort((utilisation, -labels.reward[ok]))]
    plans: list[Masks] = []
    seen: set[bytes] = set()
    for label in ranked.tolist():
        mask = labels.mask(label, m)
        signature = np.packbits(mask).tobytes()
        if signature not in seen:
            seen.add(signature)
            plans.append(mask)
            if len(plans) == keep:
                break
    return np.array(plans, dtype=bool).reshape(len(plans), m)
