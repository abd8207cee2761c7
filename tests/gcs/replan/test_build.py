"""Building the solver-level problem from a scenario."""

from __future__ import annotations

import numpy as np
import pytest

from gcs.replan.build import START_ID, build_problem, situation_from_scenario
from gcs.replan.exact import solve_exact
from gcs.replan.greedy import solve_greedy
from missions.loader import load_scenario
from missions.scenario import Scenario


@pytest.fixture(scope="module")
def built(default_scenario: Scenario):  # type: ignore[no-untyped-def]
    return build_problem(default_scenario, situation_from_scenario(default_scenario))


def test_nodes_are_start_unvisited_waypoints_and_base(built, default_scenario: Scenario) -> None:  # type: ignore[no-untyped-def]
    """Visited originals are gone; the start is the hover point and the goal is base."""
    p = built.problem
    visited = default_scenario.waypoint_ids[: default_scenario.replan_point.next_index]
    assert not set(visited) & set(p.node_ids)
    assert p.node_ids[p.start] == START_ID and p.node_ids[p.goal] == "BASE"
    assert len(p.node_ids) == 53 - len(visited) + 2


def test_rewards_are_five_for_originals_and_one_for_alternates(built) -> None:  # type: ignore[no-untyped-def]
    """Original waypoints are worth 5, alternates 1, start and base nothing."""
    p = built.problem
    assert set(p.rewards[p.originals]) == {5.0}
    others = np.setdiff1d(p.candidates, p.originals)
    assert set(p.rewards[others]) == {1.0}
    assert p.rewards[p.start] == 0 and p.rewards[p.goal] == 0


def test_candidate_order_follows_the_original_trajectory(built) -> None:  # type: ignore[no-untyped-def]
    """Sorted by the ordering rule, the originals appear in their flying order."""
    p = built.problem
    in_order = [int(c) for c in p.candidates if c in set(p.originals.tolist())]
    assert in_order == p.originals.tolist()


def test_originals_lie_on_t_and_the_cutoff_drops_far_waypoints(built) -> None:  # type: ignore[no-untyped-def]
    """Distance to T is 0 for originals; a 25 m cutoff leaves fewer candidates, all originals."""
    p = built.problem
    assert np.all(p.distance_to_trajectory_m[p.originals] == 0)
    reduced = p.within_cutoff(25.0)
    assert len(reduced.candidates) < len(p.candidates)
    assert set(p.originals.tolist()) <= set(reduced.candidates.tolist())


def test_arcs_include_the_dwell_at_their_head(built, default_scenario: Scenario) -> None:  # type: ignore[no-untyped-def]
    """Time of start -> w exceeds the pure travel time by w's dwell."""
    p = built.problem
    w = int(p.originals[0])
    dwell = default_scenario.environment.dwell_s(p.node_ids[w], 85.0)
    travel = built.nodes.paths.horizontal_m[p.start, w] / 6.0
    assert p.time_s[p.start, w] == pytest.approx(dwell + travel, rel=0.05)


@pytest.mark.parametrize("name", ["default", "harder"])
def test_scenario_needs_search(name: str) -> None:
    """In default and harder the optimum drops an original and the greedy plan falls short."""
    s = load_scenario(name)
    p = build_problem(s, situation_from_scenario(s)).problem.within_cutoff(s.replanning.cutoff_m)
    best = solve_exact(p, order="ordered", time_limit_s=30)
    assert best.optimal
    assert len(set(best.route) & set(p.originals.tolist())) < len(p.originals)
    greedy = solve_greedy(p)
    assert greedy is not None and p.route_reward(greedy) < best.reward
