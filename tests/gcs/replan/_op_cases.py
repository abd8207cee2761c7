"""Small random directed problems and brute-force optima, shared by the exact and baseline tests."""

from __future__ import annotations

from itertools import combinations, permutations

import numpy as np

from gcs.replan.problem import ReplanProblem, Resources


def random_problem(
    rng: np.random.Generator, *, n: int, slack: float = 0.5, max_originals: int | None = None,
    n_originals: int = 0,
) -> ReplanProblem:
    """Directed, asymmetric matrices (triangle inequality not guaranteed); start 0, goal 1.

    Limits are ``slack`` of the cost of visiting every candidate in index order, per resource.
    """
    xy = rng.uniform(0.0, 100.0, size=(n, 2))
    base = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    dist = base * rng.uniform(1.0, 1.5, size=(n, n))
    time_s = dist / 10.0 * rng.uniform(0.8, 1.3, size=(n, n)) + 5.0
    energy = time_s * rng.uniform(0.05, 0.09, size=(n, n))
    for m in (dist, time_s, energy):
        np.fill_diagonal(m, 0.0)
    cands = np.arange(2, n)
    full = [0, *cands.tolist(), 1]
    a, b = np.array(full[:-1]), np.array(full[1:])
    limits = Resources(
        distance_m=slack * dist[a, b].sum(), time_s=slack * time_s[a, b].sum(),
        energy_wh=slack * energy[a, b].sum(),
    )
    rewards = np.zeros(n)
    rewards[2:] = rng.integers(1, 6, size=n - 2)
    return ReplanProblem(
        node_ids=tuple(f"w{i}" for i in range(n)),
        positions_enu_m=np.column_stack([xy, np.zeros(n)]),
        rewards=rewards, distance_m=dist, time_s=time_s, energy_wh=energy, start=0, goal=1,
        limits=limits, candidates=cands, order=rng.permutation(n).astype(np.float64),
        originals=cands[:n_originals], max_originals=max_originals,
    )


def brute_force(problem: ReplanProblem, *, ordered: bool) -> float:
    """Best reward over every subset (ordered: in candidate order; free: every permutation)."""
    best = -1.0
    cands = [int(c) for c in problem.candidates]
    for k in range(len(cands) + 1):
        for subset in combinations(cands, k):
            routes = [list(subset)] if ordered else (list(p) for p in permutations(subset))
            for route in routes:
                if not problem.check_route(route, ordered=ordered):
                    best = max(best, problem.route_reward(route))
                    break
    return best
