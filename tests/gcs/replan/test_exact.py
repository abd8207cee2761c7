"""The exact MILP: optimality against brute force, feasibility from scratch, deadlines."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gcs.replan.build import build_problem, situation_from_scenario
from gcs.replan.exact import _granularity, _lp_bound, _two_cycle_rows, _usable_arcs, solve_exact
from gcs.replan.problem import Resources
from missions.scenario import Scenario
from tests.gcs.replan._op_cases import brute_force, random_problem


def test_ordered_matches_brute_force_over_ordered_subsets() -> None:
    """Ordered: the optimum equals the best subset visited in candidate order."""
    problem = random_problem(np.random.default_rng(3), n=10, slack=0.45, n_originals=3,
                             max_originals=2)
    result = solve_exact(problem, order="ordered", time_limit_s=30)
    assert result.optimal
    assert result.reward == pytest.approx(brute_force(problem, ordered=True))


def test_free_matches_brute_force_over_permutations() -> None:
    """Free order on 7 candidates: the optimum equals the best over all permutations."""
    problem = random_problem(np.random.default_rng(11), n=9, slack=0.5)
    result = solve_exact(problem, order="free", time_limit_s=30)
    assert result.optimal
    assert result.reward == pytest.approx(brute_force(problem, ordered=False))


def test_free_order_beats_ordered_when_the_order_is_bad() -> None:
    """Free order can only do at least as well as the ordered variant on the same problem."""
    problem = random_problem(np.random.default_rng(5), n=10, slack=0.4)
    ordered = solve_exact(problem, order="ordered", time_limit_s=30)
    free = solve_exact(problem, order="free", time_limit_s=30)
    assert free.reward >= ordered.reward


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**31 - 1), n=st.integers(3, 7), slack=st.floats(0.05, 1.2),
    n_originals=st.integers(0, 3), cap=st.one_of(st.none(), st.integers(0, 2)),
    order=st.sampled_from(["ordered", "free"]),
)
def test_every_route_is_feasible_from_scratch_and_optimal(
    seed: int, n: int, slack: float, n_originals: int, cap: int | None, order: str
) -> None:
    """Random directed problems: the route passes check_route and equals brute force."""
    problem = random_problem(np.random.default_rng(seed), n=n, slack=slack,
                             n_originals=min(n_originals, n - 2), max_originals=cap)
    result = solve_exact(problem, order=order, time_limit_s=30)  # type: ignore[arg-type]
    best = brute_force(problem, ordered=order == "ordered")
    if best < 0:
        assert result.status == "infeasible" and result.route is None
        return
    assert result.route is not None
    assert problem.check_route(result.route, ordered=order == "ordered") == []
    assert result.optimal and result.reward == pytest.approx(best)


def test_a_route_whose_flow_sits_on_its_lower_bound_is_found() -> None:
    """Route (2, 3), reward 7, uses exactly the shortest time to each of its arcs: HiGHS's
    presolve once refuted it against a cutoff of 6 and [3, 4] was returned as optimal."""
    problem = random_problem(np.random.default_rng(1420), n=5, slack=0.96875, n_originals=0)
    result = solve_exact(problem, order="ordered", time_limit_s=30)
    assert result.optimal and result.reward == brute_force(problem, ordered=True) == 7.0


def test_direct_flight_over_the_limits_is_infeasible() -> None:
    """Limits below every route, even start->goal: status infeasible, no route."""
    problem = random_problem(np.random.default_rng(1), n=6)
    tight = replace(problem, limits=Resources(distance_m=1e-3, time_s=1e-3, energy_wh=1e-3))
    result = solve_exact(tight, order="free", time_limit_s=10)
    assert result.status == "infeasible"
    assert result.route is None and not result.optimal


def test_max_originals_caps_the_originals_kept() -> None:
    """With every candidate an original and at most one kept, the plan keeps at most one."""
    problem = random_problem(np.random.default_rng(2), n=8, slack=1.5, n_originals=6,
                             max_originals=1)
    result = solve_exact(problem, order="free", time_limit_s=10)
    assert result.route is not None
    assert len(set(result.route) & set(problem.originals.tolist())) == 1


def test_time_limit_returns_incumbent_bound_and_gap() -> None:
    """Hit the deadline: a feasible incumbent, optimal False, bound above reward, a gap (70
    nodes: HiGHS does not close this one's gap in 5 s; 45 it proves optimal in about 0.3 s)."""
    problem = random_problem(np.random.default_rng(7), n=70, slack=0.2)
    result = solve_exact(problem, order="free", time_limit_s=0.3)
    assert result.status == "time_limit" and not result.optimal
    assert result.route is not None
    assert problem.check_route(result.route, ordered=False) == []
    assert result.bound > result.reward
    assert result.gap == pytest.approx((result.bound - result.reward) / result.bound)


def test_optimal_result_has_zero_gap_and_bound_equal_reward() -> None:
    """A proven optimum reports its reward as bound and a zero gap."""
    problem = random_problem(np.random.default_rng(9), n=12, slack=0.4)
    result = solve_exact(problem, order="free", time_limit_s=30)
    assert result.optimal and result.status == "optimal"
    assert result.bound == result.reward and result.gap == 0.0


def test_unknown_order_is_rejected() -> None:
    """Only 'ordered' and 'free' are orders."""
    problem = random_problem(np.random.default_rng(0), n=5)
    with pytest.raises(ValueError, match="order"):
        solve_exact(problem, order="sideways", time_limit_s=1)  # type: ignore[arg-type]


def test_reward_step_is_the_gcd_of_whole_rewards_and_unknown_otherwise() -> None:
    """Rewards 5 and 10: routes step by 5; a reward of 2.5 leaves no known step."""
    problem = random_problem(np.random.default_rng(2), n=6)
    rewards = np.array([0.0, 0.0, 5.0, 10.0, 15.0, 10.0])
    assert _granularity(replace(problem, rewards=rewards)) == 5.0
    rewards[3] = 2.5
    assert _granularity(replace(problem, rewards=rewards)) == 0.0


def test_root_lp_bound_rounds_down_to_the_reward_step(default_scenario: Scenario) -> None:
    """Default scenario, free order over all nodes: the LP relaxation's value is below 50, so
    with whole rewards its bound is 49, which the optimum reaches."""
    problem = build_problem(default_scenario, situation_from_scenario(default_scenario)).problem
    core = _usable_arcs(problem, "free", 2)
    bound = _lp_bound(replace(core, flowed=()), problem, _two_cycle_rows(core), 60.0, 1.0)
    result = solve_exact(problem, order="free", time_limit_s=60)
    assert bound == 49.0
    assert result.optimal and result.reward == bound
