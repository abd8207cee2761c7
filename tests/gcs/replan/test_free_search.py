"""Free-order iterated local search: feasible, optimal on small problems, anytime, stoppable."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import pytest

from gcs.replan.free_search import _space, _tighten, search_free
from gcs.replan.problem import ReplanProblem, Resources
from tests.gcs.replan._op_cases import brute_force, random_problem
from tests.gcs.replan.conftest import make_problem

# Unit square corners between start (0,0) and goal (0,0.01): the crossing order is 2-opt's job.
_SQUARE = [(0, 0), (0, 0.01), (1, 0), (0, 1), (1, 1)]


def _search(problem: ReplanProblem, seconds: float = 0.3, **kw: object) -> list[int]:
    result = search_free(problem, rng=np.random.default_rng(0),
                         stop_at_s=time.perf_counter() + seconds, **kw)  # type: ignore[arg-type]
    return result.route


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_reaches_the_brute_force_optimum_on_small_directed_problems(seed: int) -> None:
    """7 candidates, asymmetric costs, three resources, an originals cap: the optimum, feasible."""
    problem = random_problem(np.random.default_rng(seed), n=9, slack=0.45, n_originals=3,
                             max_originals=2)
    route = _search(problem)
    assert problem.check_route(route, ordered=False) == []
    assert problem.route_reward(route) == pytest.approx(brute_force(problem, ordered=False))


def test_tighten_uncrosses_a_path() -> None:
    """Visiting (1,0), (0,1), (1,1) crosses itself; tightening visits (1,0), (1,1), (0,1)."""
    p = make_problem(_SQUARE, [0, 0, 1, 1, 1], limit=100.0)
    assert _tighten(_space(p), [0, 2, 3, 4, 1]) == [0, 2, 4, 3, 1]


def test_visits_every_corner_when_the_budget_allows_it() -> None:
    """4.02 fits all three corners (3.99 uncrossed); the search visits them and says so."""
    p = make_problem(_SQUARE, [0, 0, 1, 1, 1], limit=4.02)
    result = search_free(p, rng=np.random.default_rng(0), stop_at_s=time.perf_counter() + 1)
    assert sorted(result.route) == [2, 3, 4]
    assert result.stop_reason == "complete"


def test_most_originals_rule_holds() -> None:
    """Every candidate an original, at most one kept: the route keeps at most one."""
    problem = random_problem(np.random.default_rng(4), n=8, slack=1.5, n_originals=6,
                             max_originals=1)
    route = _search(problem)
    assert len(set(route) & set(problem.originals.tolist())) == 1


def test_empty_route_when_even_the_direct_flight_is_over_the_limits() -> None:
    """Limits below every route: the empty route, flagged by check_route, never a waypoint."""
    problem = random_problem(np.random.default_rng(1), n=6)
    tight = replace(problem, limits=Resources(distance_m=1e-3, time_s=1e-3, energy_wh=1e-3))
    assert _search(tight) == []


def test_stall_stops_before_the_deadline() -> None:
    """With a stall count, the search ends on its own long before a far stop time."""
    problem = random_problem(np.random.default_rng(2), n=12, slack=0.4)
    t0 = time.perf_counter()
    result = search_free(problem, rng=np.random.default_rng(0), stop_at_s=t0 + 60, stall=20)
    assert result.stop_reason == "stall"
    assert time.perf_counter() - t0 < 10


def test_never_worse_than_its_start() -> None:
    """Started from a feasible route, the result has at least its reward."""
    problem = random_problem(np.random.default_rng(5), n=12, slack=0.4)
    start = _search(problem, 0.2)
    again = search_free(problem, rng=np.random.default_rng(9), stop_at_s=time.perf_counter(),
                        start=start)
    assert again.reward >= problem.route_reward(start)


def test_an_infeasible_start_is_refused() -> None:
    """A start route over the limits is a caller's error, named in the message."""
    problem = random_problem(np.random.default_rng(1), n=8, slack=0.2)
    everything = [int(c) for c in problem.candidates]
    with pytest.raises(ValueError, match="not feasible"):
        search_free(problem, rng=np.random.default_rng(0), stop_at_s=time.perf_counter() + 0.1,
                    start=everything)
