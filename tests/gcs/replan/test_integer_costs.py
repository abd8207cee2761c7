"""The solvers on integer costs (PyVRP, the free-order engine; OR-Tools, a benchmark baseline):
feasible routes, the most-originals rule, near-optimal rewards."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest

from bench.planner.ortools_baseline import solve_ortools
from gcs.replan.pyvrp_engine import solve_pyvrp
from gcs.replan.problem import ReplanProblem, Resources
from tests.gcs.replan._op_cases import brute_force, random_problem

pytest.importorskip("ortools")
pytest.importorskip("pyvrp")

Solver = Callable[[ReplanProblem, float], "list[int] | None"]
SOLVERS = [solve_ortools, solve_pyvrp]


@pytest.mark.parametrize("solve", SOLVERS, ids=lambda f: f.__name__)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_route_is_feasible_and_reaches_the_optimum_on_small_problems(
    solve: Solver, seed: int
) -> None:
    """7 candidates, directed costs: the route passes check_route and is brute-force optimal."""
    problem = random_problem(np.random.default_rng(seed), n=9, slack=0.45, n_originals=3,
                             max_originals=2)
    route = solve(problem, 0.3)
    assert route is not None
    assert problem.check_route(route, ordered=False) == []
    assert problem.route_reward(route) == pytest.approx(brute_force(problem, ordered=False))


@pytest.mark.parametrize("solve", SOLVERS, ids=lambda f: f.__name__)
def test_most_originals_rule_holds(solve: Solver) -> None:
    """Every candidate an original, at most one kept: the route keeps at most one."""
    problem = random_problem(np.random.default_rng(4), n=8, slack=1.5, n_originals=6,
                             max_originals=1)
    route = solve(problem, 0.3)
    assert route is not None
    assert len(set(route) & set(problem.originals.tolist())) <= 1


@pytest.mark.parametrize("solve", SOLVERS, ids=lambda f: f.__name__)
def test_no_route_when_even_the_direct_flight_is_over_the_limits(solve: Solver) -> None:
    """Limits below every route: None, never an infeasible plan."""
    problem = random_problem(np.random.default_rng(1), n=6)
    tight = replace(problem, limits=Resources(distance_m=1e-3, time_s=1e-3, energy_wh=1e-3))
    assert solve(tight, 0.2) is None
