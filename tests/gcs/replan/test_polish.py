"""The local search that polishes the GA's plan (our improvement over the paper)."""

from __future__ import annotations

import numpy as np
import pytest

from gcs.replan.build import build_problem, situation_from_scenario
from gcs.replan.exact import solve_exact
from gcs.replan.ga import GAParams, Mods, solve_ga
from gcs.replan.greedy import solve_greedy
from gcs.replan.polish import PAIR_WINDOW, neighbourhood, polish_route
from missions.loader import load_scenario


@pytest.fixture(scope="module")
def harder():  # type: ignore[no-untyped-def]
    s = load_scenario("harder")
    return build_problem(s, situation_from_scenario(s)).problem.within_cutoff(s.replanning.cutoff_m)


def test_neighbourhood_has_every_add_drop_and_exchange() -> None:
    """For 2 chosen of 5: 5 flips + 2x3 swaps + 2x3 one-for-two exchanges."""
    mask = np.array([True, False, True, False, False])
    moves = neighbourhood(mask)
    assert len(moves) == 5 + 6 + 6
    assert {int(m.sum()) for m in moves} == {1, 2, 3}


def test_polish_never_loses_reward_and_stays_feasible(harder) -> None:  # type: ignore[no-untyped-def]
    """From the greedy plan, the polished plan is feasible and at least as rewarding."""
    start = solve_greedy(harder)
    polished = polish_route(harder, start)
    assert harder.check_route(polished, ordered=True) == []
    assert harder.route_reward(polished) >= harder.route_reward(start)


def test_polished_ga_reaches_the_optimum_where_the_ga_stalls(harder) -> None:  # type: ignore[no-untyped-def]
    """On harder, a small GA (100 x 25) stalls short of the optimum; polishing its plan reaches it.

    (At Table 1's 1000 x 100 the GA itself reaches the optimum, so the stall is shown on a small
    budget; seed 1 is one of the seeds that stalls.)
    """
    best = solve_exact(harder, order="ordered", time_limit_s=30).reward
    ga = solve_ga(harder, params=GAParams(population_size=100, generations=25),
                  mods=Mods.parse("BCD"), rng=np.random.default_rng(1))
    assert ga.reward < best
    assert harder.route_reward(polish_route(harder, ga.route)) == best


def test_one_for_two_exchanges_take_the_free_candidates_nearest_in_the_order() -> None:
    """With more than 2 x PAIR_WINDOW free candidates, the pairs come from the nearest ones."""
    m = 4 * PAIR_WINDOW
    mask = np.zeros(m, dtype=bool)
    mask[0] = True
    two = [move for move in neighbourhood(mask) if move.sum() == 2 and not move[0]]
    added = np.array([np.flatnonzero(move) for move in two])
    assert len(two) == (2 * PAIR_WINDOW) * (2 * PAIR_WINDOW - 1) // 2
    assert added.max() == 2 * PAIR_WINDOW


def test_a_stop_time_already_past_returns_the_plan_it_was_given(harder) -> None:  # type: ignore[no-untyped-def]
    """Polishing with no time left changes nothing: the service deadline bounds ga+ls."""
    start = solve_greedy(harder)
    assert polish_route(harder, start, stop_at_s=0.0) == start
