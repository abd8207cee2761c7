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
    for a in (arcs, is_original, limits, scale):
        a.setflags(write=False)
    return Space(
        problem=problem, nodes=nodes, arcs=arcs, rewards=problem.rewards[nodes].copy(),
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


def route_resources(space: Space, masks: Masks) -> NDArray[np.float64]:
    """Resources of start -> selected columns in order -> goal, for every row at once."""
    p, m = masks.shape
    idx = np.arange(m)
    last = np.maximum.accumulate(np.where(masks, idx, -1), axis=1)
    prev = np.empty_like(last)
    prev[:, 0] = -1
    prev[:, 1:] = last[:, :-1]
    legs = space.arcs[prev + 1, idx]
    legs[~masks] = 0.0
    return legs.sum(axis=1) + space.arcs[last[:, -1] + 1, m]


def feasible_rows(space: Space, masks: Masks, resources: NDArray[np.float64]) -> NDArray[np.bool_]:
    within = np.all(resources <= space.limits, axis=1)
    kept = (masks & space.is_original).sum(axis=1)
    return within & (kept <= space.max_originals)


def evaluate(space: Space, masks: Masks) -> Evaluation:
    """Fitness is the route's reward when feasible and 0 otherwise (never selected as a parent).

    Utilisation is the share of the tightest limit used: Algorithm 4's "less resource".
    """
    resources = route_resources(space, masks)
    reward = masks.astype(np.float64) @ space.rewards
    feasible = feasible_rows(space, masks, resources)
    fitness = np.where(feasible, reward, 0.0)
    utilisation = np.max(resources / space.limit_scale, axis=1)
    return Evaluation(resources=resources, reward=reward, feasible=feasible, fitness=fitness,
                      utilisation=utilisation)
