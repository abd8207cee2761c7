"""A quick feasible route for the exact solver to start from (greedy insertion, ruin and recreate).

scipy's HiGHS interface takes no starting solution, so the MILP is instead asked only for routes
better than this one: a good incumbent lets HiGHS prune at once, and when the incumbent already
reaches the trivial bound (all reachable reward) no MILP is solved at all.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import NDArray

from gcs.replan.problem import ReplanProblem


def _mats(problem: ReplanProblem) -> NDArray[np.float64]:
    return np.stack([problem.distance_m, problem.time_s, problem.energy_wh])


def _used(mats: NDArray[np.float64], path: list[int]) -> NDArray[np.float64]:
    a, b = np.array(path[:-1]), np.array(path[1:])
    return mats[:, a, b].sum(axis=1)


def _fill(
    problem: ReplanProblem, mats: NDArray[np.float64], route: list[int], *, ordered: bool,
    pool: NDArray[np.int64],
) -> list[int]:
    """Insert nodes of ``pool`` one at a time, best reward per normalised cost first."""
    limits = problem.limits.as_array()
    scale = 1.0 / np.maximum(limits, 1e-12)
    originals = set(int(o) for o in problem.originals)
    rank = np.zeros(problem.n)
    rank[problem.candidates] = np.arange(len(problem.candidates))
    rank[problem.start], rank[problem.goal] = -1.0, float(len(problem.candidates))
    route = list(route)
    while True:
        inside = set(route)
        kept = len(inside & originals)
        free = [int(k) for k in pool if int(k) not in inside]
        if problem.max_originals is not None and kept >= problem.max_originals:
            free = [k for k in free if k not in originals]
        if not free:
            return route
        path = [problem.start, *route, problem.goal]
        used = _used(mats, path)
        ks = np.array(free)
        a, b = np.array(path[:-1]), np.array(path[1:])
        # delta[r, k, t]: extra resource r when k goes between path[t] and path[t+1].
        delta = (
            mats[:, a[None, :], ks[:, None]] + mats[:, ks[:, None], b[None, :]]
            - mats[:, a, b][:, None, :]
        )
        ok = np.all(used[:, None, None] + delta <= limits[:, None, None] * (1 + 1e-12), axis=0)
        if ordered:
            # Rank = position in the stored candidate order, as in the MILP's DAG (ties broken).
            ranks = rank[np.array(path)]
            rk = rank[ks][:, None]
            ok &= (ranks[None, :-1] < rk) & (rk < ranks[None, 1:])
        if not ok.any():
            return route
        cost = np.tensordot(scale, delta, axes=1)
        score = np.where(ok, problem.rewards[ks][:, None] / (1e-9 + np.maximum(cost, 0.0)), -np.inf)
        k, t = np.unravel_index(int(np.argmax(score)), score.shape)
        route.insert(int(t), int(ks[k]))


def quick_route(
    problem: ReplanProblem, *, ordered: bool, rng: np.random.Generator,
    rounds: int = 150, budget_s: float = 0.5,
) -> list[int] | None:
    """A feasible route (possibly empty), or None if not even start->goal fits."""
    if problem.check_route([], ordered=ordered):
        return None
    mats = _mats(problem)
    scale = 1.0 / np.maximum(problem.limits.as_array(), 1e-12)
    pool = problem.candidates[problem.rewards[problem.candidates] > 0]

    def key(r: list[int]) -> tuple[float, float]:
        used = _used(mats, [problem.start, *r, problem.goal])
        return (problem.route_reward(r), -float(scale @ used))

    best = _fill(problem, mats, [], ordered=ordered, pool=pool)
    best_key = key(best)
    current, current_key = best, best_key
    t0 = time.perf_counter()
    for _ in range(rounds):
        if time.perf_counter() - t0 > budget_s or not current:
            break
        n_drop = int(rng.integers(1, max(2, len(current) // 3) + 1))
        drop = set(rng.choice(current, size=min(n_drop, len(current)), replace=False).tolist())
        kept = [v for v in current if v not in drop]
        trial = _fill(problem, mats, kept, ordered=ordered, pool=pool)
        trial_key = key(trial)
        if trial_key >= current_key:
            current, current_key = trial, trial_key
            if trial_key > best_key:
                best, best_key = trial, trial_key
    return best
