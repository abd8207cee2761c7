"""The exact reference solver: a MILP over arcs, solved with HiGHS (``scipy.optimize.milp``).

Variables are one binary per usable arc and one per candidate (visited or not). Flow leaves the
start once, enters the goal once, and is conserved at every candidate; the three resources and
the most-originals rule are plain linear rows.

- ``order="ordered"`` keeps only arcs that go forward in the candidates' stored order (the GA's
  search space). The arc graph is then a DAG, so flow conservation alone yields a simple path.
- ``order="free"`` allows every arc; subtours are cut lazily. Each round solves the MILP, and
  every cycle detached from the start->goal path gets generalised subtour elimination rows
  (one per node of the cycle). The detached path alone is always a feasible incumbent, and each
  round's objective bounds the optimum, so a deadline still yields incumbent, bound and gap.

Arcs that cannot lie on any feasible route (shortest start->i plus arc plus shortest j->goal
exceeds a limit, per resource) are left out before the model is built.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import shortest_path

from gcs.replan.problem import ReplanProblem, Resources

Order = Literal["ordered", "free"]

# HiGHS stops at a relative gap of 1e-4 by default; the reference solver must prove the optimum.
_MIP_REL_GAP = 1e-9
# Same slack as Resources.within, so pruning never removes an arc check_route would accept.
_TOL = 1e-9


@dataclass(frozen=True, slots=True, kw_only=True)
class ExactResult:
    """What the MILP found.

    ``status`` is "optimal", "time_limit" (``route`` is the best incumbent, or None if there is
    none) or "infeasible" (no route at all fits the limits; ``bound`` is -inf). ``gap`` is
    (bound - reward) / max(|bound|, 1e-9), 0 when optimal.
    """

    route: list[int] | None
    reward: float
    resources: Resources
    optimal: bool
    bound: float
    gap: float
    runtime_s: float
    status: str
    rounds: int


@dataclass(frozen=True, slots=True, kw_only=True)
class _Model:
    arcs: NDArray[np.int64]  # (A, 2) global node indices
    cands: NDArray[np.int64]  # candidates that keep at least one arc in and out
    costs: NDArray[np.float64]  # (3, A) distance, time, energy per arc


def _usable_arcs(problem: ReplanProblem, order: Order) -> _Model:
    s, g = problem.start, problem.goal
    cands = problem.candidates
    m = len(cands)
    if order == "ordered":
        p, q = np.triu_indices(m, k=1)
    elif order == "free":
        p, q = np.nonzero(~np.eye(m, dtype=bool))
    else:
        raise ValueError(f"order must be 'ordered' or 'free', got {order!r}")
    arcs = np.concatenate(
        [
            np.stack([cands[p], cands[q]], axis=1),
            np.stack([np.full(m, s), cands], axis=1),
            np.stack([cands, np.full(m, g)], axis=1),
            np.array([[s, g]]),
        ]
    ).astype(np.int64)
    mats = (problem.distance_m, problem.time_s, problem.energy_wh)
    limits = problem.limits.as_array()
    keep = np.ones(len(arcs), dtype=bool)
    for mat, limit in zip(mats, limits):
        sp = shortest_path(mat, method="D", directed=True)
        lower = sp[s, arcs[:, 0]] + mat[arcs[:, 0], arcs[:, 1]] + sp[arcs[:, 1], g]
        keep &= lower <= limit * (1 + _TOL) + _TOL
    arcs = arcs[keep]
    touched = np.intersect1d(arcs[:, 1], arcs[:, 0])
    used = cands[np.isin(cands, touched)]
    # A candidate that lost all its in- or out-arcs cannot be visited: drop its dangling arcs.
    ends_ok = np.isin(arcs[:, 0], np.append(used, s)) & np.isin(arcs[:, 1], np.append(used, g))
    arcs = arcs[ends_ok]
    costs = np.stack([mat[arcs[:, 0], arcs[:, 1]] for mat in mats])
    return _Model(arcs=arcs, cands=used, costs=costs)


def _rows(model: _Model, problem: ReplanProblem) -> tuple[list[LinearConstraint], int]:
    """Flow, resource and most-originals rows; returns them and the number of variables."""
    arcs, cands = model.arcs, model.cands
    n_arc, n_c = len(arcs), len(cands)
    n_var = n_arc + n_c
    col_of = {int(c): n_arc + k for k, c in enumerate(cands)}
    s, g = problem.start, problem.goal
    rows, cols, vals, lo, hi = [], [], [], [], []

    def add(r_cols: list[int], r_vals: list[float], r_lo: float, r_hi: float) -> None:
        r = len(lo)
        rows.extend([r] * len(r_cols))
        cols.extend(r_cols)
        vals.extend(r_vals)
        lo.append(r_lo)
        hi.append(r_hi)

    idx = np.arange(n_arc)
    add(idx[arcs[:, 0] == s].tolist(), [1.0] * int(np.sum(arcs[:, 0] == s)), 1.0, 1.0)
    add(idx[arcs[:, 1] == g].tolist(), [1.0] * int(np.sum(arcs[:, 1] == g)), 1.0, 1.0)
    for c in cands:
        for end in (0, 1):
            a = idx[arcs[:, end] == c].tolist()
            add([*a, col_of[int(c)]], [1.0] * len(a) + [-1.0], 0.0, 0.0)
    for r, limit in enumerate(problem.limits.as_array()):
        add(idx.tolist(), model.costs[r].tolist(), -np.inf, float(limit))
    if problem.max_originals is not None:
        kept = [col_of[int(o)] for o in problem.originals if int(o) in col_of]
        if kept:
            add(kept, [1.0] * len(kept), -np.inf, float(problem.max_originals))
    a = coo_matrix((vals, (rows, cols)), shape=(len(lo), n_var)).tocsr()
    return [LinearConstraint(a, np.array(lo), np.array(hi))], n_var


def _two_cycle_rows(model: _Model) -> list[LinearConstraint]:
    """x_ij + x_ji <= y_i for every pair: the subtour cuts of size two, added up front."""
    arcs = model.arcs
    n_arc = len(arcs)
    col_of = {int(c): n_arc + k for k, c in enumerate(model.cands)}
    pos = {(int(i), int(j)): k for k, (i, j) in enumerate(arcs)}
    rows, cols, vals = [], [], []
    r = 0
    for (i, j), k in pos.items():
        back = pos.get((j, i))
        if back is None or i not in col_of or j not in col_of:
            continue
        rows += [r, r, r]
        cols += [k, back, col_of[i]]
        vals += [1.0, 1.0, -1.0]
        r += 1
    if r == 0:
        return []
    a = coo_matrix((vals, (rows, cols)), shape=(r, n_arc + len(model.cands))).tocsr()
    return [LinearConstraint(a, -np.inf, 0.0)]


def _subtour_rows(model: _Model, cycles: list[list[int]]) -> LinearConstraint:
    """For a cycle S and each k in S: arcs inside S <= sum of y over S minus y_k."""
    arcs = model.arcs
    n_arc = len(arcs)
    col_of = {int(c): n_arc + k for k, c in enumerate(model.cands)}
    rows, cols, vals = [], [], []
    r = 0
    for cycle in cycles:
        inside = np.flatnonzero(np.isin(arcs[:, 0], cycle) & np.isin(arcs[:, 1], cycle)).tolist()
        for k in cycle:
            others = [col_of[i] for i in cycle if i != k]
            rows += [r] * (len(inside) + len(others))
            cols += inside + others
            vals += [1.0] * len(inside) + [-1.0] * len(others)
            r += 1
    a = coo_matrix((vals, (rows, cols)), shape=(r, n_arc + len(model.cands))).tocsr()
    return LinearConstraint(a, -np.inf, 0.0)


def _split(model: _Model, x: NDArray[np.float64], start: int, goal: int) -> tuple[list[int], list[list[int]]]:
    """The start->goal path (inner nodes) and the detached cycles of a 0/1 arc vector."""
    chosen = model.arcs[x[: len(model.arcs)] > 0.5]
    succ = {int(i): int(j) for i, j in chosen}
    path: list[int] = []
    node = succ[start]
    while node != goal:
        path.append(node)
        node = succ[node]
    left = set(succ) - set(path) - {start}
    cycles = []
    while left:
        first = left.pop()
        cycle, node = [first], succ[first]
        while node != first:
            cycle.append(node)
            left.discard(node)
            node = succ[node]
        cycles.append(cycle)
    return path, cycles


def _nogood_row(model: _Model, x: NDArray[np.float64]) -> LinearConstraint:
    """Forbid exactly this arc set: HiGHS accepts rows violated within its feasibility tolerance."""
    used = np.flatnonzero(x[: len(model.arcs)] > 0.5)
    a = coo_matrix(
        (np.ones(len(used)), (np.zeros(len(used), dtype=int), used)),
        shape=(1, len(model.arcs) + len(model.cands)),
    ).tocsr()
    return LinearConstraint(a, -np.inf, len(used) - 1.0)


def _gap(bound: float, reward: float) -> float:
    return max(0.0, (bound - reward) / max(abs(bound), 1e-9))


def solve_exact(problem: ReplanProblem, *, order: Order, time_limit_s: float) -> ExactResult:
    """The proven optimum of ``problem``, or incumbent, bound and gap at ``time_limit_s``."""
    t0 = time.perf_counter()
    ordered = order == "ordered"
    model = _usable_arcs(problem, order)
    base, n_var = _rows(model, problem)
    cuts = [] if ordered else _two_cycle_rows(model)
    c = np.zeros(n_var)
    c[len(model.arcs):] = -problem.rewards[model.cands]
    best: list[int] | None = [] if not problem.check_route([], ordered=ordered) else None
    bound = float(np.sum(np.maximum(problem.rewards[model.cands], 0.0)))
    rounds = 0
    status = "time_limit"
    while True:
        left_s = time_limit_s - (time.perf_counter() - t0)
        if left_s <= 0:
            break
        rounds += 1
        res = milp(
            c,
            constraints=base + cuts,
            integrality=np.ones(n_var),
            bounds=Bounds(0.0, 1.0),
            options={"time_limit": left_s, "mip_rel_gap": _MIP_REL_GAP},
        )
        if res.status == 2:
            # Cuts only remove non-simple or out-of-tolerance routes, so an incumbent is optimal.
            status = "infeasible" if best is None else "optimal"
            break
        if res.status not in (0, 1):
            raise RuntimeError(f"HiGHS failed: {res.message}")
        dual = getattr(res, "mip_dual_bound", None)
        if dual is not None and np.isfinite(dual):
            bound = min(bound, -float(dual))
        if res.x is None:
            break
        path, cycles = _split(model, res.x, problem.start, problem.goal)
        fits = not problem.check_route(path, ordered=ordered)
        if fits and (best is None or problem.route_reward(path) > problem.route_reward(best)):
            best = path
        if cycles:
            cuts.append(_subtour_rows(model, cycles))
            continue
        if not fits:
            cuts.append(_nogood_row(model, res.x))
            continue
        if res.status == 0:
            status = "optimal"
        break
    runtime_s = time.perf_counter() - t0
    if status == "infeasible" or best is None:
        return ExactResult(
            route=None, reward=0.0, resources=Resources(distance_m=0.0, time_s=0.0, energy_wh=0.0),
            optimal=False, bound=-np.inf if status == "infeasible" else bound,
            gap=0.0 if status == "infeasible" else np.inf, runtime_s=runtime_s, status=status,
            rounds=rounds,
        )
    reward = problem.route_reward(best)
    if status == "optimal":
        bound = max(bound, reward)
    return ExactResult(
        route=best, reward=reward, resources=problem.route_resources(best),
        optimal=status == "optimal", bound=bound,
        gap=0.0 if status == "optimal" else _gap(bound, reward), runtime_s=runtime_s,
        status=status, rounds=rounds,
    )
