from __future__ import annotations

import time

import numpy as np

from gcs.replan.ga import GAParams, Mods, solve_ga
from gcs.replan.ga.evaluate import evaluate, make_space
from gcs.replan.ga.population import fast_start_population, random_population, waypoint_values
from gcs.replan.problem import ReplanProblem
from tests.gcs.replan.conftest import build_synthetic_problem, make_problem


def test_every_algorithm_1_candidate_is_feasible(rng: np.random.Generator) -> None:
    """Algorithm 1 only adds a waypoint while the route still fits the limits and the cap."""
    for seed, share in ((0, 0.8), (1, 0.5), (2, 1.2)):
        space = make_space(build_synthetic_problem(seed, budget_share=share))
        masks = fast_start_population(space, 300, 5.0, rng)
        assert evaluate(space, masks).feasible.all()


def test_algorithm_1_candidates_cannot_take_another_waypoint(
        synthetic_problem: ReplanProblem, rng: np.random.Generator) -> None:
    """Every waypoint is tried once, so no candidate has room for a further feasible insertion."""
    space = make_space(synthetic_problem)
    masks = fast_start_population(space, 30, 5.0, rng)
    for mask in masks:
        for j in np.flatnonzero(~mask):
            grown = mask.copy()
            grown[j] = True
            assert not evaluate(space, grown[None]).feasible[0]


def test_algorithm_1_seeds_originals_more_often_than_random(
        synthetic_problem: ReplanProblem, rng: np.random.Generator) -> None:
    """The partial original trajectory and the value function make originals dominate."""
    space = make_space(synthetic_problem)
    fast = fast_start_population(space, 300, 5.0, rng)
    rand = random_population(space, 300, rng)
    def share(masks: np.ndarray) -> float:
        return float((masks & space.is_original).sum() / max(masks.sum(), 1))

    assert share(fast) > 2 * share(rand)


def test_value_floors_the_distance_of_originals() -> None:
    """Originals at 0 m from T are valued as if at the floor distance; far ones at their own."""
    p = make_problem([(0, 0), (10, 0), (3, 0), (6, 40)], [0, 0, 5, 1], limit=100.0,
                     originals=(2,), dist_to_t=[0, 0, 0.0, 40.0])
    np.testing.assert_allclose(waypoint_values(make_space(p), 5.0), [1.0, 1 / 40])


def test_random_population_spans_sizes(synthetic_problem: ReplanProblem,
                                       rng: np.random.Generator) -> None:
    """Vanilla initialisation draws the number of waypoints uniformly, empty to all."""
    space = make_space(synthetic_problem)
    sizes = random_population(space, 2000, rng).sum(axis=1)
    assert sizes.min() <= 2 and sizes.max() >= space.m - 2
    assert abs(sizes.mean() - space.m / 2) < 2


def test_algorithm_1_stopped_in_the_past_returns_empty_feasible_routes(
        synthetic_problem: ReplanProblem, rng: np.random.Generator) -> None:
    """A stop time already gone: no insertion is made, and every route (start to goal) fits."""
    space = make_space(synthetic_problem)
    masks = fast_start_population(space, 30, 5.0, rng, stop_at_s=time.perf_counter() - 1.0)
    assert masks.shape == (30, space.m) and not masks.any()
    assert evaluate(space, masks).feasible.all()


def test_the_ga_stops_its_fast_start_at_the_deadline(synthetic_problem: ReplanProblem) -> None:
    """The initial population counts against the deadline too: with none left, Algorithm 1
    inserts nothing and the GA returns the route straight home (on 800 waypoints the fast start
    alone takes a few tenths of a second, more than a short deadline has)."""
    result = solve_ga(synthetic_problem, params=GAParams(), mods=Mods.parse("BCD"),
                      rng=np.random.default_rng(0), deadline_s=1e-9)
    assert result.generations == 0 and result.route == [] and result.feasible
    full = solve_ga(synthetic_problem, params=GAParams(), mods=Mods.parse("BCD"),
                    rng=np.random.default_rng(0), deadline_s=None, max_generations=0)
    assert full.route != []
