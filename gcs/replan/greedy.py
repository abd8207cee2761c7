"""A greedy reference planner: best reward per marginal energy first, ordered insertion.

Not the paper's method: the baseline a mission designer would write first, used to show where a
search pays off (the harder scenario is one where it falls short of the optimum).
"""

from __future__ import annotations

import numpy as np

from gcs.replan.problem import ReplanProblem


def solve_greedy(problem: ReplanProblem) -> list[int] | None:
    """Insert, in trajectory order, the candidate with the best reward per extra Wh while feasible.

    Returns None when even start -> goal breaks the limits.
    """
    if problem.check_route([], ordered=True):
        return None
    route: list[int] = []
    remaining = [int(c) for c in problem.candidates]
    while remaining:
        best, best_score = None, -np.inf
        base_energy = problem.route_resources(route).energy_wh
        for c in remaining:
            trial = sorted([*route, c], key=lambda i: problem.order[i])
            if problem.check_route(trial, ordered=True):
                continue
            extra = problem.route_resources(trial).energy_wh - base_energy
            score = problem.rewards[c] / max(extra, 1e-6)
            if score > best_score:
                best, best_score = c, score
        if best is None:
            break
        route = sorted([*route, best], key=lambda i: problem.order[i])
        remaining.remove(best)
    return route
