"""A replanning problem in integer costs, for routing solvers that take nothing else (PyVRP,
OR-Tools).

Every arc cost is scaled and rounded UP and every limit rounded DOWN, so a plan such a solver
calls feasible is feasible in real units (a little conservative: at most one unit of the scale
per arc). Every route is re-checked with ``check_route`` before it is returned
(``checked_route``); one that fails is reported as None.
"""

from __future__ import annotations

import logging
import math

import numpy as np
from numpy.typing import NDArray

from gcs.replan.problem import ReplanProblem

log = logging.getLogger(__name__)


def local_nodes(problem: ReplanProblem) -> NDArray[np.int64]:
    """Local numbering: 0 = start, 1..m = candidates, m + 1 = goal."""
    return np.array([problem.start, *problem.candidates, problem.goal], dtype=np.int64)


def scaled_costs(
    matrix: NDArray[np.float64], limit: float, units: float
) -> tuple[NDArray[np.int64], int]:
    """Costs rounded up and the limit rounded down, ``units`` integer steps per limit."""
    scale = units / limit if limit > 0 else units
    return np.ceil(matrix * scale).astype(np.int64), int(math.floor(limit * scale))


def checked_route(problem: ReplanProblem, route: list[int] | None, solver: str,
             check: bool = True) -> list[int] | None:
    if route is None or not check:
        return route
    problems = problem.check_route(route, ordered=False)
    if problems:
        log.warning("%s returned an infeasible route %s: %s", solver, route, problems)
        return None
    return route


def prize_units(problem: ReplanProblem) -> float:
    """Integer prize per unit of reward, so the smallest positive reward becomes 1.0 units."""
    positive = problem.rewards[problem.candidates]
    positive = positive[positive > 0]
    return 1.0 / float(positive.min()) if len(positive) else 1.0


def distinct_resources(problem: ReplanProblem) -> list[tuple[NDArray[np.float64], float]]:
    mats = (problem.distance_m, problem.time_s, problem.energy_wh)
    out: list[tuple[NDArray[np.float64], float]] = []
    for mat, limit in zip(mats, problem.limits.as_array()):
        if not any(lim == limit and np.array_equal(m, mat) for m, lim in out):
            out.append((mat, float(limit)))
    return out
