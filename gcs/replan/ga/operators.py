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


def mutate(space: Space, masks: Masks, rate: float, rng: np.random.Generator,
           ops: NDArray[np.int64] | None = None, *,
           ev: Evaluation | None = None) -> tuple[Masks, Evaluation]:
    """Algorithm 3 for every row: with probability ``rate`` add, subtract or replace one waypoint.

    The new candidate is kept only if it is feasible (limits and the originals cap); otherwise, or
    when the operation does not apply (add to a full, subtract from an empty candidate), the
    candidate is returned unchanged. ``ops`` forces the operation per row (tests). Returns the
    candidates and their evaluation (``ev``, the input's, is reused for unchanged rows).
    """
    p, m = masks.shape
    out = masks.copy()
    ev = evaluate(space, masks) if ev is None else ev
    rows = np.flatnonzero(rng.random(p) <= rate)
    if len(rows) == 0 or m == 0:
        return out, ev
    op = rng.integers(0, 3, size=len(rows)) if ops is None else np.asarray(ops)[rows]
    sub = masks[rows]
    has_in, has_out = sub.any(axis=1), (~sub).any(axis=1)
    col_in = _random_column(sub, rng)
    col_out = _random_column(~sub, rng)
    add = (op == MutationOp.ADD) & has_out
    drop = (op == MutationOp.SUBTRACT) & has_in
    swap = (op == MutationOp.REPLACE) & has_in & has_out
    new = sub.copy()
    r = np.arange(len(rows))
    new[r[add | swap], col_out[add | swap]] = True
    new[r[drop | swap], col_in[drop | swap]] = False
    applied = np.flatnonzero(add | drop | swap)
    if len(applied) == 0:
        return out, ev
    new_ev = evaluate(space, new[applied])
    ok = np.flatnonzero(new_ev.feasible)
    out[rows[applied[ok]]] = new[applied[ok]]
    return out, ev.replaced(rows[applied[ok]], new_ev.take(ok))
