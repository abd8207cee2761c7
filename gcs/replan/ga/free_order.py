"""Free-order mode (not in the paper): for instances whose candidates have no trajectory order,
such as the classic OP benchmark.

The ordered GA runs over a giant tour (nearest neighbour from the start through every candidate,
then 2-opt); any subset visited in giant-tour order is a sub-path of a short path. The best plan
is then repaired: 2-opt of its own visiting order, and cheapest insertion of further waypoints
while the limits allow, repeated until neither helps. Later rounds (solver.solve_ga) run over the
order the best plan defines, the other candidates inserted where they cost least.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gcs.replan.problem import ReplanProblem

_EPS = 1e-9


def scalar_cost(problem: ReplanProblem) -> NDArray[np.float64]:
    """Arc cost as the sum of its resources in units of their limits (what the plan spends)."""
    lim = problem.limits.as_array()
    scale = np.where(lim > 0, lim, 1.0)
    return problem.distance_m / scale[0] + problem.time_s / scale[1] + problem.energy_wh / scale[2]


def two_opt(w: NDArray[np.float64], path: list[int],
            problem: ReplanProblem | None = None) -> list[int]:
    """Best-improvement 2-opt of a start..goal path under a directed cost (ends fixed).

    Reversing p[i+1..j] changes the two cut arcs and runs the segment backwards, which costs the
    backward prefix sums on a directed matrix. With ``problem``, a move must also keep the route
    within the limits.
    """
    path = list(path)
    while len(path) >= 4:
        p = np.asarray(path)
        fwd = np.concatenate([[0.0], np.cumsum(w[p[:-1], p[1:]])])
        bwd = np.concatenate([[0.0], np.cumsum(w[p[1:], p[:-1]])])
        n = len(p)
        i = np.arange(n - 1)[:, None]
        j = np.arange(n - 1)[None, :]
        valid = j >= i + 2
        jj = np.minimum(j + 1, n - 1)
        ii = np.minimum(i + 1, n - 1)
        delta = (w[p[i], p[j]] + w[p[ii], p[jj]] + (bwd[j] - bwd[ii])
                 - w[p[i], p[ii]] - w[p[j], p[jj]] - (fwd[j] - fwd[ii]))
        delta = np.where(valid, delta, np.inf)
        moved = False
        for flat in np.argsort(delta, axis=None, kind="stable")[:8]:
            a, b = divmod(int(flat), n - 1)
            if not delta[a, b] < -_EPS:
                break
            cand = path[: a + 1] + path[a + 1 : b + 1][::-1] + path[b + 1 :]
            if problem is None or problem.route_resources(cand[1:-1]).within(problem.limits):
                path, moved = cand, True
                break
        if not moved:
            return path
    return path


def giant_tour_order(problem: ReplanProblem) -> NDArray[np.float64]:
    """A rank for every node: start, the candidates in nearest-neighbour + 2-opt order, goal."""
    w = scalar_cost(problem)
    left = [int(c) for c in problem.candidates]
    path = [problem.start]
    while left:
        k = int(np.argmin(w[path[-1], left]))
        path.append(left.pop(k))
    return _rank(problem, two_opt(w, [*path, problem.goal]))


def _rank(problem: ReplanProblem, path: list[int]) -> NDArray[np.float64]:
    rank = np.full(problem.n, float(len(path)))
    rank[np.asarray(path)] = np.arange(len(path), dtype=np.float64)
    return rank


def order_around(problem: ReplanProblem, route: list[int]) -> NDArray[np.float64]:
    """Ranks for a new round: ``route`` as it is, every other candidate at its cheapest place."""
    w = scalar_cost(problem)
    path = [problem.start, *route, problem.goal]
    taken = set(path)
    for c in (int(c) for c in problem.candidates if int(c) not in taken):
        p = np.asarray(path)
        extra = w[p[:-1], c] + w[c, p[1:]] - w[p[:-1], p[1:]]
        path.insert(int(np.argmin(extra)) + 1, c)
    return _rank(problem, path)


def _insert_best(problem: ReplanProblem, w: NDArray[np.float64],
                 path: list[int]) -> list[int] | None:
    """The feasible cheapest insertion with the most reward per unit of scalar cost, if any."""
    used = problem.route_resources(path[1:-1]).as_array()
    limits = problem.limits.as_array() * (1 + 1e-9) + 1e-9
    out = np.setdiff1d(problem.candidates, path)
    if len(out) == 0:
        return None
    kept = len(set(path) & set(problem.originals.tolist()))
    cap = np.inf if problem.max_originals is None else problem.max_originals
    allowed = out[~(np.isin(out, problem.originals) & (kept >= cap))]
    if len(allowed) == 0:
        return None
    p = np.asarray(path)
    a, b = p[:-1], p[1:]
    mats = (problem.distance_m, problem.time_s, problem.energy_wh)
    c = allowed[:, None]
    extra = np.stack([m[a, c] + m[c, b] - m[a, b] for m in mats], axis=-1)
    fits = np.all(used + extra <= limits, axis=-1)
    if not fits.any():
        return None
    dw = w[a, c] + w[c, b] - w[a, b]
    gain = problem.rewards[allowed][:, None] / np.maximum(dw, _EPS)
    gain = np.where(fits & (problem.rewards[allowed][:, None] > 0), gain, -np.inf)
    if not np.isfinite(gain.max()):
        return None
    ci, t = divmod(int(np.argmax(gain)), len(a))
    return path[: t + 1] + [int(allowed[ci])] + path[t + 1 :]


def improve_route(problem: ReplanProblem, route: list[int]) -> list[int]:
    """2-opt the visiting order, then add waypoints by cheapest insertion while they fit."""
    w = scalar_cost(problem)
    path = two_opt(w, [problem.start, *route, problem.goal], problem)
    while (grown := _insert_best(problem, w, path)) is not None:
        path = two_opt(w, grown, problem)
    return path[1:-1]
