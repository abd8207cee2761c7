from __future__ import annotations

import numpy as np
import pytest

from gcs.replan.ga import GAParams, Mods, solve_ga
from gcs.replan.ga.free_order import improve_route, scalar_cost, two_opt
from gcs.replan.problem import ReplanProblem
from tests.gcs.replan.conftest import make_problem

# Unit square corners between start (0,0) and goal (0,0.01): the crossing order is 2-opt's job.
_SQUARE = [(0, 0), (0, 0.01), (1, 0), (0, 1), (1, 1)]


def test_two_opt_uncrosses_a_path() -> None:
    """Visiting (1,0), (0,1), (1,1) crosses itself; 2-opt finds (1,0), (1,1), (0,1)."""
    p = make_problem(_SQUARE, [0, 0, 1, 1, 1], limit=100.0)
    assert two_opt(scalar_cost(p), [0, 2, 3, 4, 1]) == [0, 2, 4, 3, 1]


def test_improve_route_fills_what_fits() -> None:
    """From an empty plan, cheapest insertion adds all three corners when the 4.01 budget allows."""
    p = make_problem(_SQUARE, [0, 0, 1, 1, 1], limit=4.02)
    route = improve_route(p, [])
    assert sorted(route) == [2, 3, 4]
    assert p.check_route(route, ordered=False) == []


def test_free_order_plan_is_feasible(synthetic_problem: ReplanProblem) -> None:
    """Free order may reorder the visit; its plan re-checks feasible with ordered=False."""
    params = GAParams(population_size=60, generations=15)
    free = solve_ga(synthetic_problem, params=params, mods=Mods.parse("ABC"),
                    rng=np.random.default_rng(3), order="free")
    assert free.feasible and free.reward > 0
    assert synthetic_problem.check_route(free.route, ordered=False) == []


def test_free_order_on_a_classic_op_instance() -> None:
    """A Tsiligirides instance (no trajectory, no originals) is solved feasibly in free order."""
    op = pytest.importorskip("bench.planner.op_instances")
    paths = [p for p in op.instance_paths() if p.stem == "tsiligirides_problem_2_budget_15"]
    if not paths:
        pytest.skip("classic OP data not available")
    problem = op.read_instance(paths[0])
    result = solve_ga(problem, params=GAParams(population_size=80, generations=20),
                      mods=Mods.parse("BC"), rng=np.random.default_rng(0), order="free")
    assert result.feasible and result.reward > 0


def test_unknown_order_is_refused(synthetic_problem: ReplanProblem) -> None:
    """Only "ordered" and "free" are orders."""
    with pytest.raises(ValueError):
        solve_ga(synthetic_problem, rng=np.random.default_rng(0),
                 order="random")  # type: ignore[arg-type]
