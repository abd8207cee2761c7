"""PyVRP as the free-order planner's engine (``free_plan``): prize collecting (optional clients
with prizes), one vehicle type with separate start and end depots.

PyVRP has two route resources, distance (``max_distance``) and duration (``shift_duration``).
Distance maps to distance; time and energy are folded into one duration per arc,
max(time/limit_t, energy/limit_e) in units of 1e-5 of the limit. A sum of maxima bounds each
sum, so this is sufficient (never admits an infeasible plan) and exact when one of the two
dominates on every arc (time and energy are nearly proportional on our drones; on the classic OP
instances all three resources are the same). The most-originals rule is a load: originals
deliver 1, the capacity is ``max_originals``. PyVRP is imported inside the functions.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gcs.replan.integer_costs import checked_route, local_nodes, prize_units, scaled_costs
from gcs.replan.problem import ReplanProblem

# PyVRP penalises excess load per unit, with a bounded penalty; one original of load must cost
# more than the prize it brings, or the search prefers to keep too many originals.
_LOAD_UNIT = 10**6


def pyvrp_data(problem: ReplanProblem) -> tuple[object, NDArray[np.int64]]:
    """The problem as PyVRP ``ProblemData`` (prize collecting, as described above) and the local
    numbering of its locations (0 start, 1..m candidates, m + 1 goal)."""
    from pyvrp import Client, Depot, Location, ProblemData, VehicleType

    nodes = local_nodes(problem)
    m = len(nodes)
    sub = np.ix_(nodes, nodes)
    units = 1e5
    dist, max_dist = scaled_costs(problem.distance_m[sub], problem.limits.distance_m, units)
    lt = problem.limits.time_s
    le = problem.limits.energy_wh
    folded = np.maximum(
        problem.time_s[sub] / (lt if lt > 0 else 1e-12),
        problem.energy_wh[sub] / (le if le > 0 else 1e-12),
    )
    dur, max_dur = scaled_costs(folded, 1.0, units)
    for mat in (dist, dur):
        np.fill_diagonal(mat, 0)
    xy = problem.positions_enu_m[nodes, :2]
    locations = [Location(x=float(x), y=float(y)) for x, y in xy]
    is_orig = np.isin(nodes, problem.originals)
    # A prize unit outweighs any feasible route's distance cost (at most ``units``).
    per_reward = prize_units(problem) * units * 10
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
    return checked_route(problem, route, "pyvrp", check)
