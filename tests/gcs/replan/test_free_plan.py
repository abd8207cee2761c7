"""The free-order planner: PyVRP and our local search in turn, every route re-checked."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gcs.replan.free_plan import solve_free
from gcs.replan.problem import Resources
from tests.gcs.replan._op_cases import brute_force, random_problem


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reaches_the_brute_force_optimum_on_small_directed_problems(seed: int) -> None:
    """7 candidates, asymmetric costs, three resources, an originals cap: the optimum, feasible."""
    problem = random_problem(np.random.default_rng(seed), n=9, slack=0.45, n_originals=3,
                             max_originals=2)
    result = solve_free(problem, seed=0, deadline_s=0.3)
    assert result.route is not None
    assert problem.check_route(result.route, ordered=False) == []
    assert result.reward == pytest.approx(brute_force(problem, ordered=False))


def test_stages_run_in_turn_and_never_lose_reward() -> None:
    """PyVRP, our local search, PyVRP again; the best reward after each stage never drops."""
    problem = random_problem(np.random.default_rng(7), n=14, slack=0.4)
    result = solve_free(problem, seed=0, deadline_s=0.4)
    assert [s.solver for s in result.stages] == ["pyvrp", "ils", "pyvrp"]
    rewards = [s.reward for s in result.stages]
    assert rewards == sorted(rewards) and rewards[-1] == result.reward


def test_keeps_to_its_deadline() -> None:
    """A 0.3 s deadline ends within 0.3 s plus one step of each search."""
    problem = random_problem(np.random.default_rng(3), n=20, slack=0.4)
    result = solve_free(problem, seed=0, deadline_s=0.3)
    assert result.runtime_s < 0.3 + 0.5


def test_none_when_even_the_direct_flight_is_over_the_limits() -> None:
    """Limits below every route: no route at all, and no stage runs."""
    problem = random_problem(np.random.default_rng(1), n=6)
    tight = replace(problem, limits=Resources(distance_m=1e-3, time_s=1e-3, energy_wh=1e-3))
    result = solve_free(tight, seed=0, deadline_s=0.2)
    assert result.route is None and result.stages == ()


def test_a_deadline_must_be_positive() -> None:
    problem = random_problem(np.random.default_rng(1), n=6)
    with pytest.raises(ValueError, match="deadline_s must be positive"):
        solve_free(problem, seed=0, deadline_s=0.0)
