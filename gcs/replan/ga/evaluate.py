"""The GA's view of a problem and the vectorised evaluation of a whole population.

A candidate is a boolean mask over ``problem.candidates`` (stored sorted by the ordering rule), so
every mask is a route that keeps the original trajectory's order: the selected candidates in column
order, between start and goal.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs.replan.problem import ReplanProblem

Masks = NDArray[np.bool_]

# Largest m for which the (m + 1) x m x (m + 1) insertion table is kept (about 24 MB at 100).
INSERTION_TABLE_MAX_M = 100


@dataclass(frozen=True, slots=True, kw_only=True)
class Space:
    """Arrays over the m candidate columns; arcs[a, b] is the resource triple of one leg.

    Row a: 0 is the start, 1 + j is column j. Column b: j is column j, m is the goal.
    """

    problem: ReplanProblem
    nodes: NDArray[np.int64]
    arcs: NDArray[np.float64]
    legs: NDArray[np.float64]
    rewards: NDArray[np.float64]
    is_original: NDArray[np.bool_]
    max_originals: int
    limits: NDArray[np.float64]
    limit_scale: NDArray[np.float64]
    dist_to_t_m: NDArray[np.float64] | None
    # Insertion table (None above INSERTION_TABLE_MAX_M columns), one row per resource: entry
    # ((a * m) + j) * (m + 1) + b is the change of a route's resource when column j goes between
    # row a and column b.
    insertion: NDArray[np.float64] | None = None

    @property
    def m(self) -> int:
        return len(self.nodes)

    def route(self, mask: NDArray[np.bool_]) -> list[int]:
        return [int(i) for i in self.nodes[mask]]

    def masks(self, routes: Sequence[Sequence[int]]) -> Masks:
        """One mask per route; every node of a route must be one of the columns."""
        column = {int(n): j for j, n in enumerate(self.nodes)}
        out = np.zeros((len(routes), self.m), dtype=bool)
        for k, route in enumerate(routes):
            try:
                out[k, [column[int(n)] for n in route]] = True
            except KeyError as exc:
                raise ValueError(f"route {k} visits node {exc.args[0]}, not a candidate") from None
        return out


def make_space(problem: ReplanProblem) -> Space:
    nodes = np.asarray(problem.candidates, dtype=np.int64)
    m = len(nodes)
    stacked = np.stack([problem.distance_m, problem.time_s, problem.energy_wh], axis=-1)
    rows = np.concatenate([[problem.start], nodes])
    cols = np.concatenate([nodes, [problem.goal]])
    arcs = np.ascontiguousarray(stacked[np.ix_(rows, cols)])
    is_original = np.isin(nodes, problem.originals)
    max_orig = m if problem.max_originals is None else int(problem.max_originals)
    # Resources.within's tolerance, so the GA never calls feasible what check_route rejects.
    lim = problem.limits.as_array()
    limits = lim * (1 + 1e-9) + 1e-9
    dist = (None if problem.distance_to_trajectory_m is None
            else np.asarray(problem.distance_to_trajectory_m[nodes], dtype=np.float64))
    # Divisor for utilisation; a zero limit can only be met by using none of that resource.
    scale = np.where(lim > 0, lim, 1.0)
    # One row per leg a -> b, flat index a * (m + 1) + b: its three resources, then the reward and
    # the originals count of its head, so one gather and one sum score a whole population.
    heads_reward = np.concatenate([problem.rewards[nodes], [0.0]])
    heads_orig = np.concatenate([is_original, [False]]).astype(np.float64)
    legs = np.concatenate([arcs, np.broadcast_to(heads_reward, (m + 1, m + 1))[..., None],
                           np.broadcast_to(heads_orig, (m + 1, m + 1))[..., None]], axis=-1)
    legs = np.ascontiguousarray(legs.reshape(-1, 5))
    insertion = None
    if m <= INSERTION_TABLE_MAX_M:
        # prev (row a) -> j -> next (column b), minus prev -> next.
        insertion = (arcs[:, :m, None, :] + arcs[1:, :, :][None, :, :, :]
                     - arcs[:, None, :, :])
        insertion = np.ascontiguousarray(insertion.reshape(-1, 3).T)
    for a in (arcs, legs, is_original, limits, scale, insertion):
        if a is not None:
            a.setflags(write=False)
    return Space(
        problem=problem, nodes=nodes, arcs=arcs, legs=legs,
        rewards=problem.rewards[nodes].copy(), is_original=is_original,
        max_originals=min(max_orig, m), limits=limits, limit_scale=scale,
        dist_to_t_m=dist, insertion=insertion,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class Evaluation:
    """Per-candidate resources (P, 3), reward, feasibility, fitness and utilisation (P,)."""

    resources: NDArray[np.float64]
    reward: NDArray[np.float64]
    feasible: NDArray[np.bool_]
    fitness: NDArray[np.float64]
    utilisation: NDArray[np.float64]

    def take(self, idx: NDArray[np.int64]) -> Evaluation:
        return Evaluation(resources=self.resources[idx], reward=self.reward[idx],
                          feasible=self.feasible[idx], fitness=self.fitness[idx],
                          utilisation=self.utilisation[idx])

    def replaced(self, rows: NDArray[np.int64], other: Evaluation) -> Evaluation:
        """A copy with ``rows`` taken from ``other`` (which has one entry per row)."""
        out = self.take(np.arange(len(self.fitness)))
        for name in ("resources", "reward", "feasible", "fitness", "utilisation"):
            getattr(out, name)[rows] = getattr(other, name)
        return out

    @staticmethod
    def concat(parts: list[Evaluation]) -> Evaluation:
        return Evaluation(**{name: np.concatenate([getattr(e, name) for e in parts])
                             for name in ("resources", "reward", "feasible", "fitness",
                                          "utilisation")})


@dataclass(frozen=True, slots=True, kw_only=True)
class Totals:
    resources: NDArray[np.float64]
    reward: NDArray[np.float64]
    kept_originals: NDArray[np.int64]


def route_totals(space: Space, masks: Masks) -> Totals:
    """Resources of start -> selected columns in order -> goal, reward and originals kept, per row.

    Works on the selected entries only: in row-major order consecutive entries of one row are
    consecutive legs. Each row's legs (its selected waypoints, then the leg to the goal) are laid
    out contiguously and summed with one reduceat, so a row's sums never depend on other rows.
    """
    p, m = masks.shape
    rows, cols = np.nonzero(masks)
    k = len(rows)
    counts = np.bincount(rows, minlength=p)
    ends = np.cumsum(counts)
    first = np.ones(k, dtype=bool)
    first[1:] = rows[1:] != rows[:-1]
    prev = np.empty_like(cols)
    prev[1:] = cols[:-1]
    prev[first] = -1
    tail = cols[np.maximum(ends - 1, 0)] if k else np.zeros(p, dtype=np.int64)
    last = np.where(counts > 0, tail, -1)
    flat = np.empty(k + p, dtype=np.int64)
    flat[np.arange(k) + rows] = (prev + 1) * (m + 1) + cols
    flat[ends + np.arange(p)] = (last + 1) * (m + 1) + m
    sums = np.add.reduceat(space.legs[flat], ends - counts + np.arange(p), axis=0)
    return Totals(resources=sums[:, :3], reward=sums[:, 3],
                  kept_originals=np.rint(sums[:, 4]).astype(np.int64))


def _feasible(space: Space, totals: Totals) -> NDArray[np.bool_]:
    within = np.all(totals.resources <= space.limits, axis=1)
    return within & (totals.kept_originals <= space.max_originals)


def feasible_rows(space: Space, masks: Masks) -> NDArray[np.bool_]:
    return _feasible(space, route_totals(space, masks))


def evaluate(space: Space, masks: Masks) -> Evaluation:
    """Fitness is the route's reward when feasible and 0 otherwise (never selected as a parent).

    Utilisation is the share of the tightest limit used: Algorithm 4's "less resource".
    """
    totals = route_totals(space, masks)
    feasible = _feasible(space, totals)
    fitness = np.where(feasible, totals.reward, 0.0)
    utilisation = np.max(totals.resources / space.limit_scale, axis=1)
    return Evaluation(resources=totals.resources, reward=totals.reward, feasible=feasible,
                      fitness=fitness, utilisation=utilisation)
