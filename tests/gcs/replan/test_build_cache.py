"""build_problem with the cached, vectorised path graph builds the same problem as the uncached
per-pair reference build (tests/missions/_reference_graph.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gcs.replan.build import BuiltProblem, Situation, build_problem, situation_from_scenario
from missions.loader import load_scenario
from missions.performance import FlightCondition
from missions.scenario import Scenario
from tests.missions._reference_graph import free_points, reference_paths


def _situations(scenario: Scenario) -> list[Situation]:
    """Hover points (random, and over the next original) at several progress points."""
    base = situation_from_scenario(scenario)
    wps = scenario.waypoint_ids
    hovers = list(free_points(scenario.environment, 3, seed=7))
    hovers.append(scenario.environment.waypoint(wps[len(wps) // 3]).enu_m)
    windy = FlightCondition(wind_east_m_s=3.0, wind_north_m_s=-2.0)
    return [dataclasses.replace(base, position_enu_m=h, next_index=k,
                                condition=windy if k % 2 else base.condition)
            for h, k in zip(hovers, (1, 4, len(wps) // 2, len(wps) // 3), strict=True)]


def _assert_same_problem(new: BuiltProblem, ref: BuiltProblem) -> None:
    p, q = new.problem, ref.problem
    assert p.node_ids == q.node_ids and new.remaining_ids == ref.remaining_ids
    assert (p.start, p.goal, p.max_originals, p.limits) == (q.start, q.goal, q.max_originals,
                                                           q.limits)
    for name in ("candidates", "originals"):
        np.testing.assert_array_equal(getattr(p, name), getattr(q, name))
    for name in ("positions_enu_m", "rewards", "distance_m", "time_s", "energy_wh", "order",
                 "distance_to_trajectory_m"):
        np.testing.assert_allclose(getattr(p, name), getattr(q, name), rtol=0.0, atol=1e-9,
                                   err_msg=name)
    a, b = new.trajectory.path_points_enu_m, ref.trajectory.path_points_enu_m
    assert a.shape == b.shape
    np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("name", ["default", "figure5", "harder"])
def test_problem_matches_the_reference_build_for_several_requests(name: str) -> None:
    """Distance/time/energy matrices, order, T and the rest equal the uncached build's."""
    scenario = load_scenario(name)
    for situation in _situations(scenario):
        new = build_problem(scenario, situation)
        with reference_paths():
            ref = build_problem(scenario, situation)
        _assert_same_problem(new, ref)
