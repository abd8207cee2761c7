"""The beam search over the trajectory order: feasible ordered plans, the optimum where it is
known, an early stop that still returns a plan, and the originals cap."""

from __future__ import annotations

import itertools
import time

import numpy as np
import pytest

from gcs.replan.beam import BeamParams, beam_search
from gcs.replan.build import build_problem, situation_from_scenario
from gcs.replan.exact import solve_exact
from gcs.replan.ga.evaluate import evaluate, make_space
from gcs.replan.problem import ReplanProblem
from missions.loader import load_scenario
from tests.gcs.replan.conftest import make_problem


@pytest.fixture(scope="module")
def harder() -> ReplanProblem:
    s = load_scenario("harder")
    return build_problem(s, situation_from_scenario(s)).problem.within_cutoff(s.replanning.cutoff_m)


def test_every_plan_is_feasible_and_ordered(harder: ReplanProblem) -> None:
    space = make_space(harder)
    plans = beam_search(space)
    assert len(plans) == 16
    for mask in plans:
        assert harder.check_route(space.route(mask), ordered=True) == []


def test_plans_are_distinct_and_best_first(harder: ReplanProblem) -> None:
    space = make_space(harder)
    plans = beam_search(space)
    assert len({mask.tobytes() for mask in plans}) == len(plans)
    rewards = evaluate(space, plans).fitness
    assert list(rewards) == sorted(rewards, reverse=True)


def test_reaches_the_proven_optimum_on_harder(harder: ReplanProblem) -> None:
    best = beam_search(make_space(harder))[0]
    exact = solve_exact(harder, order="ordered", time_limit_s=60.0)
    assert exact.optimal
    assert harder.route_reward(make_space(harder).route(best)) == pytest.approx(
        harder.route_reward(exact.route))


def test_same_problem_same_plans(harder: ReplanProblem) -> None:
    space = make_space(harder)
    assert np.array_equal(beam_search(space), beam_search(space))


def test_stop_in_the_past_still_returns_a_feasible_plan(harder: ReplanProblem) -> None:
    """Stopped before the first column: the only plan is straight from the start to the goal."""
    space = make_space(harder)
    plans = beam_search(space, stop_at_s=time.perf_counter() - 1.0)
    assert len(plans) == 1 and not plans[0].any()
    assert harder.check_route([], ordered=True) == []


def test_keeps_the_originals_cap() -> None:
    """Three originals on the way, a cap of one: the best plan keeps exactly one."""
    problem = make_problem([(0, 0), (40, 0), (10, 0), (20, 0), (30, 0), (20, 5)],
                           [0, 0, 5, 5, 5, 1], limit=100.0, originals=(2, 3, 4),
                           max_originals=1)
    space = make_space(problem)
    route = space.route(beam_search(space)[0])
    assert sum(node in (2, 3, 4) for node in route) == 1
    assert problem.check_route(route, ordered=True) == []


def test_finds_the_best_subset_of_a_small_problem() -> None:
    """Against every ordered subset of eight candidates under a binding limit."""
    rng = np.random.default_rng(7)
    xy = [(0.0, 0.0), (100.0, 0.0)] + [(float(x), float(y)) for x, y in
                                        zip(np.sort(rng.uniform(5, 95, 8)), rng.uniform(-20, 20, 8))]
    rewards = [0.0, 0.0] + rng.integers(1, 6, 8).astype(float).tolist()
    problem = make_problem(xy, rewards, limit=150.0)
    best = max(problem.route_reward(list(r))
               for k in range(9) for r in itertools.combinations(range(2, 10), k)
               if problem.check_route(list(r), ordered=True) == [])
    space = make_space(problem)
    assert problem.route_reward(space.route(beam_search(space)[0])) == best


@pytest.mark.parametrize("field", ["bins", "per_bin"])
def test_params_refuse_a_width_below_one(field: str) -> None:
    with pytest.raises(ValueError, match=field):
        BeamParams(**{field: 0})


def test_a_window_bounds_the_columns_a_plan_skips(harder: ReplanProblem) -> None:
    """With a window of w, a plan's next waypoint is at most w columns on (the first one at
    most w from the start)."""
    space = make_space(harder)
    window = 3
    for mask in beam_search(space, params=BeamParams(window=window)):
        columns = np.flatnonzero(mask)
        assert harder.check_route(space.route(mask), ordered=True) == []
        assert np.all(np.diff(np.r_[-1, columns]) <= window)


def test_a_window_as_long_as_the_mission_changes_nothing(harder: ReplanProblem) -> None:
    space = make_space(harder)
    assert np.array_equal(beam_search(space, params=BeamParams(window=space.m)),
                          beam_search(space))
