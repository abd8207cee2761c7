"""Build the solver-level ReplanProblem from a scenario and the vehicle's situation.

Nodes: the hover point (start), every waypoint not yet visited, and base (goal). Arcs carry the
obstacle-free travel plus the dwell at the arc's head, costed with the planner's performance model
under the degraded flight condition the request reports (wind, speed factor, parasitic power).
T is the *remaining* original trajectory: hover point -> remaining originals -> base.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs.replan.problem import ReplanProblem
from missions.performance import FlightCondition, PerformanceParams
from missions.resources import Resources
from missions.scenario import Scenario
from missions.trajectory import (
    NodeSet, TrajectoryIndex, arc_resources, dwell_by_node, environment_nodes, resample_path, route_polyline,
)

START_ID = "START"


@dataclass(frozen=True, slots=True, kw_only=True)
class Situation:
    """Where the vehicle hovers, what it has left, and how degraded it flies."""

    position_enu_m: NDArray[np.float64]
    next_index: int
    limits: Resources
    condition: FlightCondition


@dataclass(frozen=True, slots=True, kw_only=True)
class BuiltProblem:
    problem: ReplanProblem
    nodes: NodeSet
    trajectory: TrajectoryIndex
    remaining_ids: tuple[str, ...]


def situation_from_scenario(scenario: Scenario) -> Situation:
    """The one-shot replanning point and limits the scenario states."""
    point = scenario.replan_point
    if point is None:
        raise ValueError(f"scenario {scenario.name} has no replan_point for one-shot planning")
    return Situation(
        position_enu_m=np.array([point.east_m, point.north_m, point.alt_m]),
        next_index=point.next_index, limits=point.limits,
        condition=scenario.wind.condition(scenario.vehicle.planner_params),
    )


def build_problem(scenario: Scenario, situation: Situation,
                  params: PerformanceParams | None = None) -> BuiltProblem:
    params = params or scenario.vehicle.planner_params
    env = scenario.environment
    visited = frozenset(scenario.waypoint_ids[: situation.next_index])
    remaining = tuple(scenario.waypoint_ids[situation.next_index:])
    nodes = environment_nodes(env, extra={START_ID: situation.position_enu_m}, exclude=visited)
    base = env.base.id
    arcs = arc_resources(nodes, params, situation.condition,
                         dwell_s=dwell_by_node(env, nodes, scenario.replanning.dwell_s))
    t_points = resample_path(route_polyline(nodes, [START_ID, *remaining, base]))
    index = TrajectoryIndex(path_points_enu_m=t_points)
    dist_to_t = index.distance_m(nodes.positions_enu_m)
    order = index.arc_position_m(nodes.positions_enu_m)
    start, goal = nodes.index(START_ID), nodes.index(base)
    originals = np.array([nodes.index(i) for i in remaining], dtype=np.int64)
    # The original sequence defines the order of originals exactly, even where T doubles back
    # near a waypoint and a projection could be ambiguous.
    for rank, i in enumerate(originals):
        order[i] = max(order[i], order[originals[rank - 1]] + 1e-6) if rank else order[i]
    rewards = np.full(len(nodes.ids), scenario.replanning.reward_alternate)
    rewards[originals] = scenario.replanning.reward_original
    rewards[[start, goal]] = 0.0
    dist_to_t[originals] = 0.0
    candidates = np.array([i for i in range(len(nodes.ids)) if i not in (start, goal)],
                          dtype=np.int64)
    order[start], order[goal] = -1.0, float(order.max()) + 1.0
    problem = ReplanProblem(
        node_ids=nodes.ids, positions_enu_m=nodes.positions_enu_m, rewards=rewards,
        distance_m=arcs.distance_m, time_s=arcs.time_s, energy_wh=arcs.energy_wh,
        start=start, goal=goal, limits=situation.limits, candidates=candidates, order=order,
        originals=originals, max_originals=scenario.max_originals(len(remaining)),
        distance_to_trajectory_m=dist_to_t,
    )
    return BuiltProblem(problem=problem, nodes=nodes, trajectory=index, remaining_ids=remaining)
