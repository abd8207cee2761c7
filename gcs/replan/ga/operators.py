"""Selection, crossover and Algorithm 3's mutation, each over the whole population at once."""

from __future__ import annotations

from enum import IntEnum

import numpy as np
from numpy.typing import NDArray

from gcs.replan.ga.evaluate import Evaluation, Masks, Space, evaluate


class MutationOp(IntEnum):
    ADD = 0
    SUBTRACT = 1
    REPLACE = 2


def select_parents(fitness: NDArray[np.float64], pairs: int,
                   rng: np.random.Generator) -> NDArray[np.int64]:
    """Algorithm 4 line 21: (pairs, 2) parent indices, drawn in proportion to fitness.

    A pair may repeat an individual; when no candidate has positive fitness the draw is uniform.
    """
    weights = np.maximum(fitness, 0.0)
    total = weights.sum()
    p = None if total <= 0 else weights / total
    return rng.choice(len(fitness), size=(pairs, 2), p=p)


def crossover(space: Space, parents_a: Masks, parents_b: Masks, rate: float,
              rng: np.random.Generator, *,
              eval_a: Evaluation | None = None) -> tuple[Masks, Evaluation]:
    """One-point crossover on masks: the head of route a up to a cut, then the tail of route b.

    Any mask is an ordered route, so the child keeps the trajectory order. With probability
    1 - rate, or when the child overruns the limits, the child is a copy of parent a (the same
    accept-or-return-the-original rule as Algorithm 3). Returns the children and their evaluation
    (``eval_a``, parent a's, is reused for the copies).
    """
    n, m = parents_a.shape
    ev = evaluate(space, parents_a) if eval_a is None else eval_a
    if m < 2 or n == 0:
        return parents_a.copy(), ev
    cut = rng.integers(1, m, size=n)
    cross = rng.random(n) < rate
    children = np.where(np.arange(m) < cut[:, None], parents_a, parents_b)
    children[~cross] = parents_a[~cross]
    changed = np.flatnonzero(cross & np.any(children != parents_a, axis=1))
    if len(changed) == 0:
        return children, ev
    sub = evaluate(space, children[changed])
    bad = ~sub.feasible
    children[changed[bad]] = parents_a[changed[bad]]
    good = np.flatnonzero(~bad)
    return children, ev.replaced(changed[good], sub.take(good))


def _random_column(where: Masks, rng: np.random.Generator) -> NDArray[np.int64]:
    """A uniformly random True column per row (meaningless for rows with none)."""
    return np.argmax(np.where(where, rng.random(where.shape), -1.0), axis=1)


def _neighbours(masks: Masks, cols: NDArray[np.int64]) -> tuple[NDArray[np.int64],
                                                               NDArray[np.int64]]:
    """Per row, the selected columns just before and after ``cols[row]`` (-1 / m at the ends)."""
    m = masks.shape[1]
    idx = np.arange(m)
    prev = np.where(masks & (idx < cols[:, None]), idx, -1).max(axis=1)
    nxt = np.where(masks & (idx > cols[:, None]), idx, m).min(axis=1)
    return prev, nxt


def _removal(space: Space, masks: Masks, cols: NDArray[np.int64]) -> NDArray[np.float64]:
    """(rows, 3): what dropping the selected column ``cols[row]`` saves."""
    prev, nxt = _neighbours(masks, cols)
    a = space.arcs
    return a[prev + 1, cols] + a[cols + 1, nxt] - a[prev + 1, nxt]


def insertion_fits(space: Space, masks: Masks, used: NDArray[np.float64],
                   kept: NDArray[np.int64]) -> Masks:
    """(rows, m): column j is unselected and inserting it at its ordered place keeps the row
    within the limits and the originals cap. ``used`` and ``kept`` are the rows' current totals.

    The change of the route is exact: prev -> j + j -> next - prev -> next, with prev and next
    the row's selected neighbours of j (start and goal at the ends).
    """
    r, m = masks.shape
    idx = np.arange(m)
    prev_incl = np.maximum.accumulate(np.where(masks, idx, -1), axis=1)
    prev = np.concatenate([np.full((r, 1), -1), prev_incl[:, :-1]], axis=1)
    next_incl = np.minimum.accumulate(np.where(masks, idx, m)[:, ::-1], axis=1)[:, ::-1]
    nxt = np.concatenate([next_incl[:, 1:], np.full((r, 1), m)], axis=1)
    slack = space.limits - used
    ok = ~masks & (kept[:, None] + space.is_original[None, :] <= space.max_originals)
    if space.insertion is not None:
        flat = ((prev + 1) * m + idx) * (m + 1) + nxt
        # One resource at a time from its own contiguous row: 1-D gathers are the cheap kind.
        for k in range(3):
            ok &= np.take(space.insertion[k], flat) <= slack[:, k : k + 1]
        return ok
    a = space.arcs
    delta = a[prev + 1, idx] + a[idx + 1, nxt] - a[prev + 1, nxt]
    return ok & np.all(delta <= slack[:, None, :], axis=2)


def mutate(space: Space, masks: Masks, rate: float, rng: np.random.Generator,
           ops: NDArray[np.int64] | None = None, *,
           ev: Evaluation | None = None) -> tuple[Masks, Evaluation]:
    """Algorithm 3 for every row: with probability ``rate`` add, subtract or replace one waypoint.

    Add and replace draw the new waypoint uniformly among the unselected ones whose insertion
    keeps the route within the limits and the originals cap: Algorithm 3's single draw repeated
    until line 12 accepts it (docs/ga-choices.md, choice 9). Replace first drops a uniformly random
    selected waypoint. When the operation does not apply (nothing fits, subtract from an empty
    candidate) or the result fails the full check, the candidate is returned unchanged. ``ops``
    forces the operation per row (tests). Returns the candidates and their evaluation (``ev``, the
    input's, is reused for unchanged rows).
    """
    p, m = masks.shape
    out = masks.copy()
    ev = evaluate(space, masks) if ev is None else ev
    rows = np.flatnonzero(rng.random(p) <= rate)
    if len(rows) == 0 or m == 0:
        return out, ev
    op = rng.integers(0, 3, size=len(rows)) if ops is None else np.asarray(ops)[rows]
    sub = masks[rows]
    has_in = sub.any(axis=1)
    col_in = _random_column(sub, rng)
    r = np.arange(len(rows))
    drop = ((op == MutationOp.SUBTRACT) | (op == MutationOp.REPLACE)) & has_in
    base = sub.copy()
    base[r[drop], col_in[drop]] = False
    grow = (op == MutationOp.ADD) | ((op == MutationOp.REPLACE) & has_in)
    fits = np.zeros_like(sub)
    if grow.any():
        g = np.flatnonzero(grow)
        used = ev.resources[rows[g]].copy()
        swap_g = drop[g]
        if swap_g.any():
            # Replace: the route without its dropped waypoint, from the same insertion table.
            used[swap_g] -= _removal(space, sub[g[swap_g]], col_in[g[swap_g]])
        kept = (base[g] & space.is_original).sum(axis=1)
        fit = insertion_fits(space, base[g], used, kept)
        # w not in C: replace never puts back the waypoint it dropped.
        swap = op[g] == MutationOp.REPLACE
        fit[np.flatnonzero(swap), col_in[g[swap]]] = False
        fits[g] = fit
    can_grow = fits.any(axis=1)
    col_out = _random_column(fits, rng)
    new = base
    new[r[grow & can_grow], col_out[grow & can_grow]] = True
    applied = np.flatnonzero(((op == MutationOp.SUBTRACT) & has_in)
                             | ((op == MutationOp.ADD) & can_grow)
                             | ((op == MutationOp.REPLACE) & has_in & can_grow))
    if len(applied) == 0:
        return out, ev
    new_ev = evaluate(space, new[applied])
    ok = np.flatnonzero(new_ev.feasible)
    out[rows[applied[ok]]] = new[applied[ok]]
    return out, ev.replaced(rows[applied[ok]], new_ev.take(ok))
