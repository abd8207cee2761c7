"""The GA's view of a problem and the vectorised evaluation of a whole population.

A candidate is a boolean mask over ``problem.candidates`` (stored sorted by the ordering rule), so
every mask is a route that keeps the original trajectory's order: the selected candidates in column
order, between start and goal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs.replan.problem import ReplanProblem

Masks = NDArray[np.bool_]


@dataclass(frozen=True, slots=True, kw_only=True)
class Space:
    """Arrays over the m candidate columns; arcs[a, b] is the resource triple of one leg.

    Row a: 0 is the start, 1 + j is column j. Column b: j is column j, m is the goal.
    """

    problem: ReplanProblem
    nodes: NDArray[np.int64]
    arcs: NDArray[np.float64]
    arcs_flat: NDArray[np.float64]
    rewards: NDArray[np.float64]
    is_original: NDArray[np.bool_]
    max_originals: int
    limits: NDArray[np.float64]
    limit_scale: NDArray[np.float64]
    dist_to_t_m: NDArray[np.float64] | None

    @property
    def m(self) -> int:
        return len(self.nodes)

    def route(self, mask: NDArray[np.bool_]) -> list[int]:
        return [int(i) for i in self.nodes[mask]]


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
    # (3, (m+1)^2): one contiguous row per resource for fast gathers by flat leg index.
    arcs_flat = np.ascontiguousarray(arcs.reshape(-1, 3).T)
    for a in (arcs, arcs_flat, is_original, limits, scale):
        a.setflags(write=False)
    return Space(
        problem=problem, nodes=nodes, arcs=arcs, arcs_flat=arcs_flat, rewards=problem.rewards[nodes].copy(),
        is_original=is_original, max_originals=min(max_orig, m), limits=limits, limit_scale=scale,
        dist_to_t_m=dist,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class Evaluation:
    """Per-candidate resources (P, 3), reward, feasibility and fitness (P,)."""

    resources: NDArray[np.float64]
    reward: NDArray[np.float64]
    feasible: NDArray[np.bool_]
    fitness: NDArray[np.float64]
    utilisation: NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class Totals:
    resources: NDArray[np.float64]
    reward: NDArray[np.float64]
    kept_originals: NDArray[np.int64]


def route_totals(space: Space, masks: Masks) -> Totals:
    """Resources of start -> selected columns in order -> goal, reward and originals kept, per row.

    Works on the selected entries only: in row-major order consecutive entries of one row are
    consecutive legs, so the cost is linear in the number of selected waypoints, not in P x m.
    """
    p, m = masks.shape
    rows, cols = np.nonzero(masks)
    first = np.ones(len(rows), dtype=bool)
    first[1:] = rows[1:] != rows[:-1]
    last_in_row = np.ones(len(rows), dtype=bool)
    last_in_row[:-1] = first[1:]
    prev = np.empty_like(cols)
    prev[1:] = cols[:-1]
    prev[first] = -1
    last = np.full(p, -1, dtype=np.int64)
    last[rows[last_in_row]] = cols[last_in_row]
    flat = np.concatenate([(prev + 1) * (m + 1) + cols, (last + 1) * (m + 1) + m])
    owner = np.concatenate([rows, np.arange(p)])
    resources = np.empty((p, 3))
    for r in range(3):
        resources[:, r] = np.bincount(owner, weights=space.arcs_flat[r][flat], minlength=p)
    reward = np.bincount(rows, weights=space.rewards[cols], minlength=p)
    kept = np.bincount(rows, weights=space.is_original[cols], minlength=p).astype(np.int64)
    return Totals(resources=resources, reward=reward, kept_originals=kept)


def feasible_rows(space: Space, masks: Masks) -> NDArray[np.bool_]:
    totals = route_totals(space, masks)
    return _feasible(space, totals)


def _feasible(space: Space, totals: Totals) -> NDArray[np.bool_]:
    within = np.all(totals.resources <= space.limits, axis=1)
    return within & (totals.kept_originals <= space.max_originals)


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
