"""The free-order planner (`gcs plan --order free`, solver ``ils``): PyVRP and our iterated local
search in turn, each starting from the best route so far.

1. PyVRP (C++ iterated local search, prize collecting; see ``pyvrp_engine.pyvrp_data``) for the
   first PYVRP_SHARE of the deadline. It is far faster per move than anything in numpy, but it
   has two route resources: distance is its own, and time and energy are folded into one
   duration, max(time share, energy share) per arc, which never admits a route over either
   limit but can refuse one that fits.
2. Our iterated local search (``free_search``) in the three true resources until ILS_UNTIL of
   the deadline, from PyVRP's route: it finds what the folding or PyVRP's search missed.
3. PyVRP again, warm-started from the best route, for the rest of the deadline.

Every stage's route is re-checked from scratch (``check_route``: all three limits and the
originals cap); a route that fails is dropped, and the best feasible one is returned.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pyvrp  # noqa: F401 - loaded with this module, not inside a deadline

from gcs.replan.pyvrp_engine import solve_pyvrp
from gcs.replan.free_search import search_free
from gcs.replan.problem import ReplanProblem

PYVRP_SHARE = 0.5  # of the deadline, PyVRP's first run
ILS_UNTIL = 0.75  # of the deadline, when our local search hands back to PyVRP
_MIN_STAGE_S = 0.01  # a PyVRP run shorter than this is not started


@dataclass(frozen=True, slots=True, kw_only=True)
class Stage:
    """One stage of the free-order planner: which solver, the best reward after it, its time."""

    solver: str
    reward: float
    seconds: float


@dataclass(frozen=True, slots=True, kw_only=True)
class FreeResult:
    """The best feasible route (empty when only the direct flight fits, None when not even it
    does) and what each stage did."""

    route: list[int] | None
    reward: float
    stages: tuple[Stage, ...]
    runtime_s: float


def solve_free(problem: ReplanProblem, *, seed: int, deadline_s: float) -> FreeResult:
    """Free-order plan within ``deadline_s`` (wall clock, from the call)."""
    if deadline_s <= 0:
        raise ValueError(f"deadline_s must be positive, got {deadline_s}")
    t0 = time.perf_counter()
    if problem.check_route([], ordered=False):
        return FreeResult(route=None, reward=0.0, stages=(), runtime_s=time.perf_counter() - t0)
    best: list[int] = []
    stages: list[Stage] = []

    def keep(route: list[int] | None, solver: str, since: float) -> None:
        nonlocal best
        if (route is not None and not problem.check_route(route, ordered=False)
                and problem.route_reward(route) > problem.route_reward(best)):
            best = list(route)
        stages.append(Stage(solver=solver, reward=problem.route_reward(best),
                            seconds=time.perf_counter() - since))

    def left(until_share: float) -> float:
        return t0 + until_share * deadline_s - time.perf_counter()

    since = time.perf_counter()
    if left(PYVRP_SHARE) >= _MIN_STAGE_S:
        keep(solve_pyvrp(problem, left(PYVRP_SHARE), seed=seed, check=False), "pyvrp", since)
    since = time.perf_counter()
    found = search_free(problem, rng=np.random.default_rng(seed),
                        stop_at_s=t0 + ILS_UNTIL * deadline_s, start=best)
    keep(found.route, "ils", since)
    since = time.perf_counter()
    if left(1.0) >= _MIN_STAGE_S:
        keep(solve_pyvrp(problem, left(1.0), seed=seed + 1, check=False, initial=best or None),
             "pyvrp", since)
    return FreeResult(route=best, reward=problem.route_reward(best), stages=tuple(stages),
                      runtime_s=time.perf_counter() - t0)
