"""External routing solvers: PyVRP (the free-order engine) and OR-Tools (a baseline).

Both take integer costs, so every arc cost is scaled and rounded UP and every limit rounded
DOWN: a plan they call feasible is feasible in real units (a little conservative, at most one
unit of 1e-6 of a limit per arc for OR-Tools, 1e-5 for PyVRP). Every route is re-checked with
``check_route`` before it is returned; one that fails is reported as None.

- OR-Tools: one vehicle from the start to the goal; a dimension per distinct resource with its
  limit as capacity; a count dimension for the most-originals rule; a disjunction per candidate
  whose penalty is its reward, so dropping a waypoint costs what it is worth; arc cost is the
  route's resource use normalised by the limits (a tie-breaker far below one reward unit);
  guided local search until the time limit.
- PyVRP: prize collecting (optional clients with prizes), one vehicle type with separate start
  and end depots. It has two route resources, distance (``max_distance``) and duration
  (``shift_duration``). Distance maps to distance; time and energy are folded into one duration
  per arc, max(time/limit_t, energy/limit_e) in units of 1e-5 of the limit. A sum of maxima
  bounds each sum, so this is sufficient (never admits an infeasible plan) and exact when one of
  the two dominates on every arc (time and energy are nearly proportional on our drones; on the
  classic OP instances all three resources are the same). The most-originals rule is a load:
  originals deliver 1, the capacity is ``max_originals``.

PyVRP is also the engine of the free-order planner (``free_plan``), so it is a dependency; ortools
is optional (the ``bench`` extra). Both are imported inside the functions.
"""

from __future__ import annotations

import logging
import math

import numpy as np
from numpy.typing import NDArray

from gcs.replan.problem import ReplanProblem

log = logging.getLogger(__name__)

# PyVRP penalises excess load per unit, with a bounded penalty; one original of load must cost
# more than the prize it brings, or the search prefers to keep too many originals.
_LOAD_UNIT = 10**6


def _nodes(problem: ReplanProblem) -> NDArray[np.int64]:
    """Local numbering: 0 = start, 1..m = candidates, m + 1 = goal."""
    return np.array([problem.start, *problem.candidates, problem.goal], dtype=np.int64)


def _scaled(
    matrix: NDArray[np.float64], limit: float, units: float
) -> tuple[NDArray[np.int64], int]:
    """Costs rounded up and the limit rounded down, ``units`` integer steps per limit."""
    scale = units / limit if limit > 0 else units
    return np.ceil(matrix * scale).astype(np.int64), int(math.floor(limit * scale))


def _checked(problem: ReplanProblem, route: list[int] | None, solver: str,
             check: bool = True) -> list[int] | None:
    if route is None or not check:
        return route
    problems = problem.check_route(route, ordered=False)
    if problems:
        log.warning("%s returned an infeasible route %s: %s", solver, route, problems)
        return None
    return route


def _prize_units(problem: ReplanProblem) -> float:
    """Integer prize per unit of reward, so the smallest positive reward becomes 1.0 units."""
    positive = problem.rewards[problem.candidates]
    positive = positive[positive > 0]
    return 1.0 / float(positive.min()) if len(positive) else 1.0


def _distinct_resources(problem: ReplanProblem) -> list[tuple[NDArray[np.float64], float]]:
    mats = (problem.distance_m, problem.time_s, problem.energy_wh)
    out: list[tuple[NDArray[np.float64], float]] = []
    for mat, limit in zip(mats, problem.limits.as_array()):
        if not any(lim == limit and np.array_equal(m, mat) for m, lim in out):
            out.append((mat, float(limit)))
    return out


def solve_ortools(problem: ReplanProblem, time_limit_s: float, *,
                  check: bool = True) -> list[int] | None:
    """OR-Tools routing with guided local search; None if it finds no feasible route.

    ``check=False`` returns its route unchecked (the benchmark re-checks it and reports it).
    """
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    nodes = _nodes(problem)
    m = len(nodes)
    manager = pywrapcp.RoutingIndexManager(m, 1, [0], [m - 1])
    routing = pywrapcp.RoutingModel(manager)
    sub = np.ix_(nodes, nodes)
    tie = np.zeros((m, m))
    for k, (mat, limit) in enumerate(_distinct_resources(problem)):
        cost, cap = _scaled(mat[sub], limit, 1e6)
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
    per_reward = _prize_units(problem) * 1e4 * len(nodes)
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
    return _checked(problem, route, "ortools", check)


def pyvrp_data(problem: ReplanProblem) -> tuple[object, NDArray[np.int64]]:
    """The problem as PyVRP ``ProblemData`` (prize collecting, as described above) and the local
    numbering of its locations (0 start, 1..m candidates, m + 1 goal)."""
    from pyvrp import Client, Depot, Location, ProblemData, VehicleType

    nodes = _nodes(problem)
    m = len(nodes)
    sub = np.ix_(nodes, nodes)
    units = 1e5
    dist, max_dist = _scaled(problem.distance_m[sub], problem.limits.distance_m, units)
    lt = problem.limits.time_s
    le = problem.limits.energy_wh
    folded = np.maximum(
        problem.time_s[sub] / (lt if lt > 0 else 1e-12),
        problem.energy_wh[sub] / (le if le > 0 else 1e-12),
    )
    dur, max_dur = _scaled(folded, 1.0, units)
    for mat in (dist, dur):
        np.fill_diagonal(mat, 0)
    xy = problem.positions_enu_m[nodes, :2]
    locations = [Location(x=float(x), y=float(y)) for x, y in xy]
    is_orig = np.isin(nodes, problem.originals)
    # A prize unit outweighs any feasible route's distance cost (at most ``units``).
    per_reward = _prize_units(problem) * units * 10
    clients = [
        Client(location=local, delivery=[int(is_orig[local]) * _LOAD_UNIT],
               prize=int(round(max(float(problem.rewards[nodes[local]]), 0.0) * per_reward)),
               required=False)
        for local in range(1, m - 1)
    ]
    cap = (problem.max_originals if problem.max_originals is not None else m) * _LOAD_UNIT
    vehicle = VehicleType(num_available=1, capacity=[int(cap)], start_depot=0, end_depot=1,
                          max_distance=max_dist, shift_duration=max_dur)
    data = ProblemData(locations, clients, [Depot(location=0), Depot(location=m - 1)],
                       [vehicle], [dist], [dur])
    return data, nodes


def solve_pyvrp(problem: ReplanProblem, time_limit_s: float, *, seed: int = 0,
                check: bool = True, max_iterations: int | None = None,
                initial: list[int] | None = None) -> list[int] | None:
    """PyVRP prize-collecting search; None if its best solution is infeasible (in PyVRP's own
    terms). ``check=False`` returns its route without our re-check; ``max_iterations`` also
    stops it after that many iterations (then a seed gives one result); ``initial`` is a route
    it starts from."""
    from pyvrp import Route, Solution, solve
    from pyvrp.stop import MaxIterations, MaxRuntime, MultipleCriteria

    data, nodes = pyvrp_data(problem)
    stop = MaxRuntime(time_limit_s)
    if max_iterations is not None:
        stop = MultipleCriteria([stop, MaxIterations(max_iterations)])
    warm = None
    if initial:
        local = {int(v): k for k, v in enumerate(nodes)}
        warm = Solution(data, [Route(data, [local[int(v)] - 1 for v in initial], 0)])
    result = solve(data, stop=stop, seed=seed, collect_stats=False, display=False,
                   initial_solution=warm)
    best = result.best
    if not best.is_feasible():
        return None
    visits = [a.idx for r in best.routes() for a in r.schedule() if a.is_client()]
    # A client activity's index counts clients only; client k is local node k + 1.
    route = [int(nodes[v + 1]) for v in visits]
    return _checked(problem, route, "pyvrp", check)
