"""OR-Tools routing as a planner baseline for the benchmarks (the optional ``bench`` extra).

One vehicle from the start to the goal; a dimension per distinct resource with its limit as
capacity; a count dimension for the most-originals rule; a disjunction per candidate whose
penalty is its reward, so dropping a waypoint costs what it is worth; arc cost is the route's
resource use normalised by the limits (a tie-breaker far below one reward unit); guided local
search until the time limit. Costs are in units of 1e-6 of each limit
(``gcs.replan.integer_costs``).
"""

from __future__ import annotations

import numpy as np

from gcs.replan.integer_costs import (
    checked_route, distinct_resources, local_nodes, prize_units, scaled_costs,
)
from gcs.replan.problem import ReplanProblem


def solve_ortools(problem: ReplanProblem, time_limit_s: float, *,
                  check: bool = True) -> list[int] | None:
    """OR-Tools routing with guided local search; None if it finds no feasible route.

    ``check=False`` returns its route unchecked (the benchmark re-checks it and reports it).
    """
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    nodes = local_nodes(problem)
    m = len(nodes)
    manager = pywrapcp.RoutingIndexManager(m, 1, [0], [m - 1])
    routing = pywrapcp.RoutingModel(manager)
    sub = np.ix_(nodes, nodes)
    tie = np.zeros((m, m))
    for k, (mat, limit) in enumerate(distinct_resources(problem)):
        cost, cap = scaled_costs(mat[sub], limit, 1e6)
        cb = routing.RegisterTransitMatrix(cost.tolist())
        routing.AddDimension(cb, 0, cap, True, f"resource{k}")
        tie += mat[sub] / max(limit, 1e-12)
    # Arc costs only break ties: a feasible route's total stays below one unit of reward.
    tie_cost = np.ceil(tie * 1e3).astype(np.int64)
    routing.SetArcCostEvaluatorOfAllVehicles(routing.RegisterTransitMatrix(tie_cost.tolist()))
    if problem.max_originals is not None:
        is_orig = np.isin(nodes, problem.originals).astype(np.int64)
        cb = routing.RegisterUnaryTransitVector(is_orig.tolist())
        routing.AddDimension(cb, 0, int(problem.max_originals), True, "originals")
    per_reward = prize_units(problem) * 1e4 * len(nodes)
    for local in range(1, m - 1):
        penalty = int(round(max(float(problem.rewards[nodes[local]]), 0.0) * per_reward))
        routing.AddDisjunction([manager.NodeToIndex(local)], penalty)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    )
    params.time_limit.FromMilliseconds(max(1, int(time_limit_s * 1000)))
    solution = routing.SolveWithParameters(params)
    if solution is None:
        return None
    route: list[int] = []
    index = solution.Value(routing.NextVar(routing.Start(0)))
    while not routing.IsEnd(index):
        route.append(int(nodes[manager.IndexToNode(index)]))
        index = solution.Value(routing.NextVar(index))
    return checked_route(problem, route, "ortools", check)
