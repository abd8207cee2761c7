from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs.replan.ga import GAParams, GenerationStats, Mods, solve_ga
from gcs.replan.ga.evaluate import Evaluation
from gcs.replan.ga.evolve import Best, better_candidate, distinct_elites
from gcs.replan.problem import ReplanProblem, Resources
from tests.gcs.replan.conftest import build_synthetic_problem, make_problem

_SMALL = GAParams(population_size=60, generations=15)
# Four waypoints on the segment start -> goal: the first population already holds the optimum,
# so the best never improves and the restart counters run undisturbed.
_LINE = make_problem([(0, 0), (10, 0), (2, 0), (4, 0), (6, 0), (8, 0)], [0, 0, 1, 1, 1, 1],
                     limit=100.0)
_FLAT = GAParams(population_size=20, generations=10, improvement_iterations=3, resets_to_halt=2,
                 restart_similarity=1.0)


def test_restart_after_theta_i_generations_without_improvement() -> None:
    """E: i mod theta_I == 0 (i is 1 after an improvement) restarts the population."""
    result = solve_ga(_LINE, params=_FLAT, mods=Mods.parse("BE"), rng=np.random.default_rng(0))
    assert [s.generation for s in result.history if s.restarted] == [3, 6, 9]
    assert result.restarts == 3 and result.generations == 10


def test_halt_after_theta_reset_restarts() -> None:
    """D with E: the theta_reset-th restart without improvement in between ends the run."""
    result = solve_ga(_LINE, params=_FLAT, mods=Mods.parse("BDE"), rng=np.random.default_rng(0))
    assert result.stop_reason == "restarts"
    assert result.restarts == 2 and result.generations == 5


def test_early_stop_without_restart() -> None:
    """D without E stops where E would first restart."""
    result = solve_ga(_LINE, params=_FLAT, mods=Mods.parse("BD"), rng=np.random.default_rng(0))
    assert result.stop_reason == "early_stop" and result.generations == 2


def test_no_early_stop_runs_every_generation() -> None:
    """Without D and E the loop runs theta_N generations."""
    result = solve_ga(_LINE, params=_FLAT, mods=Mods.parse("BC"), rng=np.random.default_rng(0))
    assert result.generations == 10 and result.restarts == 0


def _population(fitness: list[float], util: list[float],
                feasible: list[bool]) -> tuple[np.ndarray, Evaluation]:
    n = len(fitness)
    masks = np.eye(n, dtype=bool)
    ev = Evaluation(resources=np.zeros((n, 3)), reward=np.array(fitness),
                    feasible=np.array(feasible), fitness=np.array(fitness),
                    utilisation=np.array(util))
    return masks, ev


_BEST = Best(mask=np.zeros(3, dtype=bool), fitness=10.0, utilisation=0.9)


@pytest.mark.parametrize(("fitness", "util", "feasible", "replaced"), [
    ([10.0, 9.0, 1.0], [0.8, 0.1, 0.1], [True] * 3, True),  # equal fitness, less resource
    ([10.0, 9.0, 1.0], [0.95, 0.1, 0.1], [True] * 3, False),  # equal fitness, more resource
    ([10.0, 9.0, 1.0], [0.9, 0.1, 0.1], [True] * 3, False),  # equal fitness, equal resource
    ([11.0, 9.0, 1.0], [0.99, 0.1, 0.1], [True] * 3, True),  # greater fitness within limits
    ([12.0, 9.0, 1.0], [1.2, 0.1, 0.1], [False, True, True], False),  # fitter but infeasible
])
def test_best_candidate_rule(fitness: list[float], util: list[float], feasible: list[bool],
                             replaced: bool) -> None:
    """Algorithm 4 line 27: fitter and feasible, or as fit and using less, replaces C*."""
    masks, ev = _population(fitness, util, feasible)
    assert (better_candidate(_BEST, masks, ev) is not None) is replaced


def test_tie_picks_the_least_used_among_the_fittest() -> None:
    """Among equally fit candidates C-hat is the one using the least of its tightest resource."""
    masks, ev = _population([10.0, 10.0, 10.0], [0.7, 0.5, 0.6], [True] * 3)
    new = better_candidate(_BEST, masks, ev)
    assert new is not None and new.utilisation == 0.5 and new.mask[1]


def test_same_seed_same_result(synthetic_problem: ReplanProblem) -> None:
    """Two runs from equal generators agree on the route and the whole history."""
    runs = [solve_ga(synthetic_problem, params=_SMALL, mods=Mods.parse("ABCDE"),
                     rng=np.random.default_rng(5)) for _ in range(2)]
    a, b = runs
    assert a.route == b.route and a.reward == b.reward
    assert [dataclasses.replace(s, elapsed_s=0.0) for s in a.history] == [
        dataclasses.replace(s, elapsed_s=0.0) for s in b.history]


def test_deadline_returns_the_best_so_far(synthetic_problem: ReplanProblem) -> None:
    """An endless run stops at the wall-clock deadline with a feasible plan."""
    params = GAParams(population_size=200, generations=100_000)
    result = solve_ga(synthetic_problem, params=params, mods=Mods.parse("ABC"),
                      rng=np.random.default_rng(0), deadline_s=0.2)
    assert result.stop_reason == "deadline"
    assert result.runtime_s < 0.2 + 0.3
    assert result.feasible and result.reward > 0


def test_max_generations_caps_theta_n(synthetic_problem: ReplanProblem) -> None:
    """max_generations limits the run and on_generation sees every generation once."""
    seen: list[GenerationStats] = []
    result = solve_ga(synthetic_problem, params=_SMALL, mods=Mods.parse("AB"),
                      rng=np.random.default_rng(0), max_generations=4, on_generation=seen.append)
    assert result.generations == 4 and [s.generation for s in seen] == [1, 2, 3, 4]


def test_no_feasible_plan_is_reported() -> None:
    """When not even start -> goal fits, the result is an empty, infeasible route."""
    p = make_problem([(0, 0), (10, 0), (5, 0)], [0, 0, 5], limit=5.0)
    result = solve_ga(p, params=_SMALL, mods=Mods.parse("B"), rng=np.random.default_rng(0))
    assert result.route == [] and not result.feasible and result.reward == 0.0


def test_cutoff_needs_distances_to_t() -> None:
    """Modification A on a problem without distance_to_trajectory_m is refused."""
    with pytest.raises(ValueError):
        solve_ga(_LINE, params=_SMALL, mods=Mods.parse("A"), rng=np.random.default_rng(0))


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000), share=st.floats(0.3, 1.3),
       mods=st.sampled_from(["vanilla", "A", "B", "C", "AB", "ABC", "ABCD", "ABCDE"]))
def test_every_returned_route_passes_check_route(seed: int, share: float, mods: str) -> None:
    """Whatever the modifications, a plan reported feasible re-checks as feasible from scratch,
    and there is one whenever flying straight to base fits."""
    problem = build_synthetic_problem(seed, n_alternates=25, budget_share=share)
    result = solve_ga(problem, params=GAParams(population_size=40, generations=8),
                      mods=Mods.parse(mods), rng=np.random.default_rng(seed))
    assert result.feasible == (problem.check_route(result.route, ordered=True) == [])
    assert result.feasible or problem.check_route([], ordered=True)
    assert result.resources == problem.route_resources(result.route)
    assert isinstance(result.resources, Resources)


def test_elites_are_the_fittest_distinct_candidates() -> None:
    """Line 18 with duplicates: each distinct plan enters the elite share once, fittest first."""
    a, b, c = [True, False, False], [False, True, False], [False, False, True]
    population = np.array([a, a, b, a, c, b])
    fitness = np.array([5.0, 5.0, 3.0, 5.0, 1.0, 3.0])
    elite = distinct_elites(population, fitness, 3)
    assert [tuple(population[k]) for k in elite] == [tuple(a), tuple(b), tuple(c)]


def test_seed_routes_join_the_first_population() -> None:
    """A one-generation GA of two, seeded with the optimum, returns it; unseeded (same random
    stream) it does not, so the seed is what found it."""
    import itertools

    problem = make_problem([(0, 0), (10, 0), (1, 3), (2, -3), (4, 3), (5, -3), (6, 3), (8, -3)],
                           [0, 0, 1, 2, 3, 4, 5, 6], limit=16.0)
    best = max((list(r) for k in range(7) for r in itertools.combinations(range(2, 8), k)
                if problem.check_route(list(r), ordered=True) == []), key=problem.route_reward)
    params = GAParams(population_size=2, generations=1)

    def run(seeds: list[list[int]]) -> float:
        return solve_ga(problem, params=params, mods=Mods.parse("vanilla"),
                        rng=np.random.default_rng(0), seed_routes=seeds).reward

    assert run([best]) == problem.route_reward(best)
    assert run([]) < problem.route_reward(best)


def test_a_seed_route_off_the_candidates_is_refused() -> None:
    with pytest.raises(ValueError, match="visits node 1, not a candidate"):
        solve_ga(_LINE, params=_SMALL, mods=Mods.parse("B"), rng=np.random.default_rng(0),
                 seed_routes=[[2, 1]])


def test_seed_routes_are_for_the_ordered_ga_only() -> None:
    with pytest.raises(ValueError, match="ordered GA only"):
        solve_ga(_LINE, params=_SMALL, mods=Mods.parse("B"), rng=np.random.default_rng(0),
                 order="free", seed_routes=[[2]])
