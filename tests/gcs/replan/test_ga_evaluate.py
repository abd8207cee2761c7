from __future__ import annotations

import numpy as np

from gcs.replan.ga.evaluate import evaluate, make_space
from gcs.replan.problem import ReplanProblem
from tests.gcs.replan.conftest import make_problem


def test_vectorised_resources_match_route_resources(synthetic_problem: ReplanProblem,
                                                    rng: np.random.Generator) -> None:
    """The population evaluation gives each mask's route the resources the problem computes."""
    space = make_space(synthetic_problem)
    masks = rng.random((40, space.m)) < rng.random((40, 1))
    masks[0] = False
    ev = evaluate(space, masks)
    for mask, used in zip(masks, ev.resources):
        expected = synthetic_problem.route_resources(space.route(mask)).as_array()
        np.testing.assert_allclose(used, expected, rtol=1e-12)


def test_feasibility_matches_check_route(synthetic_problem: ReplanProblem,
                                         rng: np.random.Generator) -> None:
    """A mask is feasible exactly when its route passes check_route(ordered=True)."""
    space = make_space(synthetic_problem)
    masks = rng.random((60, space.m)) < rng.uniform(0.0, 0.4, size=(60, 1))
    ev = evaluate(space, masks)
    checked = [not synthetic_problem.check_route(space.route(k), ordered=True) for k in masks]
    assert ev.feasible.tolist() == checked
    assert 0 < ev.feasible.sum() < len(masks)


def test_infeasible_fitness_is_zero() -> None:
    """An over-limit candidate scores 0, a feasible one its reward."""
    p = make_problem([(0, 0), (10, 0), (5, 0), (5, 30)], [0, 0, 5, 1], limit=20.0)
    space = make_space(p)
    ev = evaluate(space, np.array([[True, False], [True, True]]))
    assert ev.fitness.tolist() == [5.0, 0.0]


def test_originals_cap_makes_a_candidate_infeasible() -> None:
    """Keeping more originals than max_originals is infeasible even within resource limits."""
    p = make_problem([(0, 0), (10, 0), (3, 0), (6, 0)], [0, 0, 5, 5], limit=100.0,
                     originals=(2, 3), max_originals=1)
    ev = evaluate(make_space(p), np.array([[True, True], [True, False]]))
    assert ev.feasible.tolist() == [False, True]
