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

scipy's HiGHS takes no starting solution, so HiGHS is instead told to prune every node that
cannot beat an incumbent (its ``objective_bound``): the quick insertion heuristic's route, and in
free order our iterated local search from it (``free_search``). When the rewards are whole
numbers every route's reward is a multiple of their greatest common divisor (the reward step),
so "beat" means reach the next multiple, and every bound rounds down to a multiple. Before any
MILP the LP relaxation bounds the optimum, which often proves the incumbent optimal at once (the
replanning scenarios over all nodes: LP 49.9 on `default`, incumbent 49).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import Bounds, LinearConstraint, OptimizeResult, milp
from scipy.sparse import coo_matrix, csr_matrix, hstack
from scipy.sparse.csgraph import shortest_path

from gcs.replan._incumbent import quick_route
from gcs.replan.free_search import search_free
from gcs.replan.problem import ReplanProblem, Resources

Order = Literal["ordered", "free"]

# HiGHS stops at a relative gap of 1e-4 by default; the reference solver must prove the optimum.
_MIP_REL_GAP = 1e-9
# Same slack as Resources.within, so pruning never removes an arc check_route would accept.
_TOL = 1e-9
# Passed through scipy to HiGHS verbatim. The incumbent comes from our heuristics, so HiGHS's
# own primal heuristics mostly cost time (measured: about 2x slower on the classic instances).
_HIGHS = {"mip_heuristic_effort": 0.0}
# Free order starts with lazy subtour cuts alone (small, fast LPs: the replanning scenarios need
# 2-3 rounds); if subtours keep coming back, the resource flow joins in (classic OP instances
# needed up to 25 lazy rounds, and one round with the flow).
_LAZY_ROUNDS = 3
# The incumbent's budget (at most a fifth of the time limit): the insertion heuristic's share,
# then (free order) the local search, which also stops after this many perturbations without a
# better route.
_INCUMBENT_S = 0.5
_QUICK_SHARE = 0.2
_INCUMBENT_STALL = 15
# LP values carry HiGHS's tolerances: a value this close (in reward steps) under a step
# counts as that step.
_LP_SLACK = 1e-4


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
    lower: NDArray[np.float64]  # (3, A) least resource on arrival over the arc
    upper: NDArray[np.float64]  # (3, A) most resource on arrival that still reaches the goal
    flowed: tuple[int, ...]  # resources that carry a flow

    @property
    def n_arc(self) -> int:
        return len(self.arcs)

    @property
    def n_core(self) -> int:
        """Arc and visit variables; flow variables, if any, come after them."""
        return self.n_arc + len(self.cands)

    @property
    def n_var(self) -> int:
        return self.n_arc * (1 + len(self.flowed)) + len(self.cands)

    def y_col(self) -> dict[int, int]:
        return {int(c): self.n_arc + k for k, c in enumerate(self.cands)}

    def f_col0(self, r_pos: int) -> int:
        return self.n_arc + len(self.cands) + r_pos * self.n_arc


def _usable_arcs(problem: ReplanProblem, order: Order, flow: int) -> _Model:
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
    sps = [shortest_path(mat, method="D", directed=True) for mat in mats]
    keep = np.ones(len(arcs), dtype=bool)
    for mat, sp, limit in zip(mats, sps, limits):
        lower = sp[s, arcs[:, 0]] + mat[arcs[:, 0], arcs[:, 1]] + sp[arcs[:, 1], g]
        keep &= lower <= limit * (1 + _TOL) + _TOL
    arcs = arcs[keep]
    touched = np.intersect1d(arcs[:, 1], arcs[:, 0])
    used = cands[np.isin(cands, touched)]
    # A candidate that lost all its in- or out-arcs cannot be visited: drop its dangling arcs.
    ends_ok = np.isin(arcs[:, 0], np.append(used, s)) & np.isin(arcs[:, 1], np.append(used, g))
    arcs = arcs[ends_ok]
    i, j = arcs[:, 0], arcs[:, 1]
    costs = np.stack([mat[i, j] for mat in mats])
    # Both flow bounds get a tolerance: a route whose flow sat exactly on its lower bound was
    # refuted by HiGHS's presolve (floating error), and the optimum was lost.
    slack = _TOL * (1 + limits[:, None])
    lower = np.stack([sp[s, i] + mat[i, j] for mat, sp in zip(mats, sps)]) - slack
    upper = np.stack([limit - sp[j, g] for sp, limit in zip(sps, limits)])
    upper = np.maximum(upper + slack, lower)
    return _Model(
        arcs=arcs, cands=used, costs=costs, lower=lower, upper=upper, flowed=(flow,)
    )


def _binding_resource(problem: ReplanProblem, route: list[int] | None) -> int:
    """The resource the incumbent (or the direct flight) uses most of, relative to its limit.

    Only this one carries a flow: measured on the default scenario, a flow per resource made
    each LP about six times slower for the same root bound.
    """
    used = problem.route_resources(route or []).as_array()
    return int(np.argmax(used / np.maximum(problem.limits.as_array(), 1e-12)))


def _rows(model: _Model, problem: ReplanProblem) -> list[LinearConstraint]:
    """Flow, resource, resource-flow and most-originals rows (built with array operations)."""
    arcs, cands, n_arc = model.arcs, model.cands, model.n_arc
    s, g = problem.start, problem.goal
    m = len(cands)
    k = np.arange(n_arc)
    tail, head = arcs[:, 0], arcs[:, 1]
    # pos[v]: v's place among the candidates (-1 elsewhere); y of candidate q is n_arc + q.
    pos = np.full(problem.n, -1, dtype=np.int64)
    pos[cands] = np.arange(m)
    parts: list[tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]] = []

    def part(rows: NDArray[np.int64], cols: NDArray[np.int64], vals: NDArray[np.float64] | float
             ) -> None:
        parts.append((rows, cols, np.broadcast_to(np.asarray(vals, dtype=np.float64),
                                                  rows.shape)))

    # Row 0: one arc leaves the start; row 1: one enters the goal; rows 2 + 2q and 3 + 2q:
    # candidate q's arcs out and in each sum to y_q.
    out_row = np.where(tail == s, 0, 2 + 2 * pos[tail])
    in_row = np.where(head == g, 1, 3 + 2 * pos[head])
    part(out_row, k, 1.0)
    part(in_row, k, 1.0)
    q = np.arange(m)
    part(np.concatenate([2 + 2 * q, 3 + 2 * q]), np.tile(n_arc + q, 2), -1.0)
    lo = [1.0, 1.0] + [0.0] * (2 * m)
    hi = [1.0, 1.0] + [0.0] * (2 * m)
    for r, limit in enumerate(problem.limits.as_array()):
        part(np.full(n_arc, len(lo)), k, model.costs[r])
        lo.append(-np.inf)
        hi.append(float(limit))
    if problem.max_originals is not None:
        kept = pos[problem.originals]
        kept = kept[kept >= 0]
        if len(kept):
            part(np.full(len(kept), len(lo)), n_arc + kept, 1.0)
            lo.append(-np.inf)
            hi.append(float(problem.max_originals))
    # Resource flow f_ij: the resource used on arrival at j. It rises along the route by each
    # arc's cost, so no cycle can carry it (for positive costs), and its per-arc bounds use
    # the shortest ways from the start and to the goal: far stronger than one aggregate row.
    for fpos, r in enumerate(model.flowed):
        f0 = model.f_col0(fpos)
        cost = model.costs[r]
        first = len(lo)
        # One conservation row per node of (start, *candidates): flow out - flow in = cost out.
        node_row = np.full(problem.n, -1, dtype=np.int64)
        node_row[s] = first
        node_row[cands] = first + 1 + np.arange(m)
        part(node_row[tail], f0 + k, 1.0)
        into = (head != g) & (head != s)
        part(node_row[head[into]], f0 + k[into], -1.0)
        part(node_row[tail], k, -cost)
        lo += [0.0] * (m + 1)
        hi += [0.0] * (m + 1)
        # Then, per arc, lower and upper bound rows, interleaved.
        bound0 = len(lo)
        part(np.concatenate([bound0 + 2 * k, bound0 + 2 * k + 1]), np.tile(f0 + k, 2), 1.0)
        part(bound0 + 2 * k, k, -model.lower[r])
        part(bound0 + 2 * k + 1, k, -model.upper[r])
        lo += [0.0, -np.inf] * n_arc
        hi += [np.inf, 0.0] * n_arc
    rows = np.concatenate([p[0] for p in parts])
    cols = np.concatenate([p[1] for p in parts])
    vals = np.concatenate([p[2] for p in parts])
    a = coo_matrix((vals, (rows, cols)), shape=(len(lo), model.n_var)).tocsr()
    return [LinearConstraint(a, np.array(lo), np.array(hi))]


def _two_cycle_rows(model: _Model) -> list[LinearConstraint]:
    """x_ij + x_ji <= y_i for every pair: the subtour cuts of size two, added up front."""
    arcs = model.arcs
    n_arc = len(arcs)
    top = int(arcs.max()) + 1 if n_arc else 1
    pos = np.full(top, -1, dtype=np.int64)
    pos[model.cands] = np.arange(len(model.cands))
    key = arcs[:, 0] * top + arcs[:, 1]
    order = np.argsort(key)
    back_key = arcs[:, 1] * top + arcs[:, 0]
    at = np.minimum(np.searchsorted(key[order], back_key), n_arc - 1) if n_arc else back_key
    back = order[at] if n_arc else at
    keep = (key[back] == back_key) & (pos[arcs[:, 0]] >= 0) & (pos[arcs[:, 1]] >= 0)
    k = np.flatnonzero(keep)
    r = len(k)
    if r == 0:
        return []
    rows = np.repeat(np.arange(r), 3)
    cols = np.stack([k, back[k], n_arc + pos[arcs[k, 0]]], axis=1).ravel()
    vals = np.tile([1.0, 1.0, -1.0], r)
    a = coo_matrix((vals, (rows, cols)), shape=(r, model.n_core)).tocsr()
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
    a = coo_matrix((vals, (rows, cols)), shape=(r, model.n_core)).tocsr()
    return LinearConstraint(a, -np.inf, 0.0)


def _split(
    model: _Model, x: NDArray[np.float64], start: int, goal: int
) -> tuple[list[int], list[list[int]]]:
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
        shape=(1, model.n_core),
    ).tocsr()
    return LinearConstraint(a, -np.inf, len(used) - 1.0)


def _better(reward: float, step: float = 0.0) -> float:
    """The least reward that counts as an improvement on ``reward``: the next multiple of the
    reward step (less a tolerance) when there is one."""
    if step > 0:
        return reward + step * (1.0 - _LP_SLACK)
    return reward + 1e-7 * max(1.0, abs(reward))


def _round_down(value: float, step: float) -> float:
    """A bound on route rewards, lowered to a multiple of the step (every reward is one)."""
    return step * np.floor(value / step + _LP_SLACK) if step > 0 else value


def _gap(bound: float, reward: float) -> float:
    return max(0.0, (bound - reward) / max(abs(bound), 1e-9))


def _solve_round(
    model: _Model, problem: ReplanProblem, extra: list[LinearConstraint], time_limit_s: float,
    *, relaxed: bool = False, beat: float | None = None,
) -> OptimizeResult:
    """The MILP (or with ``relaxed`` its LP relaxation) with the ``extra`` rows; with ``beat``,
    HiGHS prunes every node whose bound cannot reach that reward (its ``objective_bound``: far
    faster to refute than a row asking for that reward, measured 1.5 s against 22 s on a classic
    instance). It may then return a worse route, or none, and the bound it reports covers only
    what it did not prune."""
    n_var = model.n_var
    integrality = np.zeros(n_var)
    integrality[: model.n_core] = 0 if relaxed else 1
    upper = np.ones(n_var)
    upper[model.n_core :] = np.inf
    c = np.zeros(n_var)
    c[model.n_arc : model.n_core] = -problem.rewards[model.cands]
    with warnings.catch_warnings():
        # scipy warns that it passes HiGHS options it does not know; that is what we want.
        warnings.simplefilter("ignore", RuntimeWarning)
        return milp(
            c,
            constraints=_rows(model, problem) + _padded(extra, n_var),
            integrality=integrality,
            bounds=Bounds(0.0, upper),
            options={"time_limit": time_limit_s, "mip_rel_gap": _MIP_REL_GAP, **_HIGHS,
                     **({} if beat is None else {"objective_bound": -beat})},
        )


def _padded(rows: list[LinearConstraint], n_var: int) -> list[LinearConstraint]:
    """Core-width rows widened with zero columns for the flow variables."""
    out = []
    for row in rows:
        a = csr_matrix(row.A)
        extra = csr_matrix((a.shape[0], n_var - a.shape[1]))
        out.append(LinearConstraint(hstack([a, extra]).tocsr(), row.lb, row.ub))
    return out


def _incumbent(problem: ReplanProblem, *, ordered: bool, budget_s: float) -> list[int] | None:
    """A good feasible route to cut off: the quick insertion heuristic, and in free order our
    iterated local search from it (the MILP then only has to prove that nothing is better)."""
    t0 = time.perf_counter()
    best = quick_route(problem, ordered=ordered, rng=np.random.default_rng(0),
                       budget_s=budget_s if ordered else _QUICK_SHARE * budget_s)
    if ordered or best is None:
        return best
    found = search_free(problem, rng=np.random.default_rng(0), stop_at_s=t0 + budget_s,
                        start=best, stall=_INCUMBENT_STALL)
    return found.route if found.reward > problem.route_reward(best) else best


def _granularity(problem: ReplanProblem) -> float:
    """The step between route rewards: the greatest common divisor of the candidates' rewards
    when they are all whole numbers, else 0 (no step known)."""
    rewards = problem.rewards[problem.candidates]
    rewards = rewards[rewards > 0]
    if len(rewards) == 0 or np.any(np.abs(rewards - np.round(rewards)) > 1e-9 * rewards.max()):
        return 0.0
    return float(np.gcd.reduce(np.round(rewards).astype(np.int64)))


def _lp_bound(model: _Model, problem: ReplanProblem, cuts: list[LinearConstraint],
              time_limit_s: float, step: float) -> float:
    """An upper bound on the optimum from the LP relaxation, rounded down to the reward step."""
    res = _solve_round(model, problem, cuts, time_limit_s, relaxed=True)
    if res.status != 0 or res.fun is None:
        return np.inf
    return _round_down(-float(res.fun), step)


def solve_exact(problem: ReplanProblem, *, order: Order, time_limit_s: float) -> ExactResult:
    """The proven optimum of ``problem``, or incumbent, bound and gap at ``time_limit_s``."""
    t0 = time.perf_counter()
    ordered = order == "ordered"
    best = _incumbent(problem, ordered=ordered, budget_s=min(_INCUMBENT_S, 0.2 * time_limit_s))
    core = _usable_arcs(problem, order, _binding_resource(problem, best))
    flowing = replace(core, flowed=core.flowed if ordered else ())
    cuts = [] if ordered else _two_cycle_rows(core)
    bound = float(np.sum(np.maximum(problem.rewards[core.cands], 0.0)))
    step = _granularity(problem)
    if (not ordered and best is not None and core.n_arc
            and bound > _better(problem.route_reward(best), step)):
        # The root LP often proves a good incumbent optimal at once (no MILP at all). Ordered,
        # it did not on the scenarios' cutoff sets (the MILP's first round, with the flow,
        # proves them in a few tenths of a second), so it is not tried there.
        left_s = time_limit_s - (time.perf_counter() - t0)
        if left_s > 0:
            bound = min(bound, _lp_bound(flowing, problem, cuts, left_s, step))
    rounds = 0
    status = "time_limit"
    while True:
        left_s = time_limit_s - (time.perf_counter() - t0)
        if best is not None and bound <= _better(problem.route_reward(best), step):
            status = "optimal"
            break
        if core.n_arc == 0:
            status = "infeasible"  # pruning left no arc: not even start->goal fits
            break
        if left_s <= 0:
            break
        rounds += 1
        if rounds > _LAZY_ROUNDS:
            flowing = core
        beat = None if best is None else _better(problem.route_reward(best), step)
        res = _solve_round(flowing, problem, cuts, left_s, beat=beat)
        if res.status == 2:
            # Only routes no better than the incumbent, non-simple ones, or ones out of
            # tolerance were cut off, so an incumbent is optimal.
            status = "infeasible" if best is None else "optimal"
            break
        if res.status not in (0, 1):
            raise RuntimeError(f"HiGHS failed: {res.message}")
        if res.x is None:
            break
        if beat is not None and -float(res.fun) < beat:
            # Nothing reaching the incumbent's next step was found. A finished search pruned
            # the rest by bound, so the incumbent is optimal; at the time limit the bound HiGHS
            # reports leaves out what it pruned, so it is not used.
            if res.status == 0:
                status = "optimal"
            break
        dual = getattr(res, "mip_dual_bound", None)
        if dual is not None and np.isfinite(dual):
            bound = min(bound, _round_down(-float(dual), step))
        path, cycles = _split(core, res.x, problem.start, problem.goal)
        fits = not problem.check_route(path, ordered=ordered)
        if fits and (best is None or problem.route_reward(path) > problem.route_reward(best)):
            best = path
        if cycles:
            cuts.append(_subtour_rows(core, cycles))
            continue
        if not fits:
            cuts.append(_nogood_row(core, res.x))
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
    # An optimum is its own bound; the running bound may still be the trivial one.
    bound = reward if status == "optimal" else max(bound, reward)
    return ExactResult(
        route=best, reward=reward, resources=problem.route_resources(best),
        optimal=status == "optimal", bound=bound,
        gap=0.0 if status == "optimal" else _gap(bound, reward), runtime_s=runtime_s,
        status=status, rounds=rounds,
    )
