"""Free-order search: an iterated local search over routes in any visiting order.

A route is start, waypoints, goal. Every resource is kept in units of its limit, and a route is
feasible when each of the three sums stays within 1 (the tolerance of ``Resources.within``).
The local search repeats, until none of them helps:

- tighten the visiting order: best-improvement 2-opt (a reversed stretch, run backwards on the
  directed matrices) and or-opt (a stretch of one to three waypoints moved elsewhere, either way
  round); the cost minimised is the tightest resource's share of its limit (plus a thousandth of
  the shares' sum, which breaks ties);
- insert waypoints by cheapest insertion, the most reward per share spent first, while any fits;
- exchange one waypoint of the route for one outside it, at that one's cheapest place, when the
  reward rises (or stays and the route gets cheaper).

Between local searches the route is perturbed (ruin and recreate): up to half its waypoints,
random ones or a consecutive stretch, are taken out (now and then all of them), often one random
waypoint that fits is forced in, and the refill's insertion scores get random noise. The
exchanges run only on a refilled route at least as good as the current one. A perturbed route
replaces the current one when it is no worse, or with a small probability that falls with its
loss (simulated annealing); after a run of perturbations without a new best the search goes back
to the best route. It stops at the stop time, or after ``stall`` perturbations in a row without
a new best.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from gcs.replan.problem import ReplanProblem

_FIT = 1.0 + 1e-9  # a share of a limit that still fits (Resources.within's relative slack)
_TIE = 1e-9  # cost changes smaller than this are no change
_SUM_WEIGHT = 1e-3  # weight of the shares' sum in the route cost (breaks ties of the maximum)
_MAX_SWAP_CELLS = 400_000  # exchange moves scored per call (route places x outsiders x places)
# A worse perturbed route is still taken with probability exp(-loss / (this x best reward)).
_TEMPERATURE = 0.05
# Share of perturbations that empty the route (then one random waypoint is forced in): the only
# way out of a region whose every neighbour is worse (measured on the Tsiligirides instances:
# 0.1 left 2 of the 11 hardest unsolved at 0.5 s of CPU, 0.2 none).
_RUIN_ALL = 0.2


@dataclass(frozen=True, slots=True, kw_only=True)
class FreeSearchResult:
    """The best route found (inner waypoints, in visiting order) and how the search went."""

    route: list[int]
    reward: float
    perturbations: int
    improvements: int
    stop_reason: str  # "deadline", "stall" or "complete" (every rewarded waypoint visited)
    runtime_s: float


@dataclass(frozen=True, slots=True, kw_only=True)
class _Space:
    share: NDArray[np.float64]  # (R, n, n) arc resources in units of their limits, R distinct
    reward: NDArray[np.float64]
    start: int
    goal: int
    pool: NDArray[np.int64]  # candidates worth visiting (positive reward)
    original: NDArray[np.bool_]
    cap: float  # most originals a route may keep


def _space(problem: ReplanProblem) -> _Space:
    limits = problem.limits.as_array()
    # A zero limit leaves room for zero-cost arcs only; a huge share rules the others out.
    scale = np.where(limits > 0, 1.0 / np.where(limits > 0, limits, 1.0), 1e12)
    share = np.stack([problem.distance_m, problem.time_s, problem.energy_wh]) * scale[:, None, None]
    # Identical shares (the classic instances have one budget three times) are checked once.
    distinct = [r for r in range(3) if not any(np.array_equal(share[r], share[q]) for q in range(r))]
    share = share[distinct]
    pool = problem.candidates[problem.rewards[problem.candidates] > 0]
    original = np.zeros(problem.n, dtype=bool)
    original[problem.originals] = True
    cap = np.inf if problem.max_originals is None else float(problem.max_originals)
    return _Space(share=share, reward=problem.rewards, start=problem.start, goal=problem.goal,
                  pool=pool.astype(np.int64), original=original, cap=cap)


def _top_total(used: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    # Row by row: faster than reductions over a short first axis.
    top = total = used[0]
    for row in used[1:]:
        top = np.maximum(top, row)
        total = total + row
    return top, total


def _cost(used: NDArray[np.float64]) -> NDArray[np.float64]:
    """Route cost from used shares (resources on axis 0)."""
    if len(used) == 1:
        return used[0]
    top, total = _top_total(used)
    return top + _SUM_WEIGHT * total


def _priced(used: NDArray[np.float64]) -> NDArray[np.float64]:
    """Route cost from used shares, +inf where a share is over its limit."""
    if len(used) == 1:
        return np.where(used[0] <= _FIT, used[0], np.inf)
    top, total = _top_total(used)
    return np.where(top <= _FIT, top + _SUM_WEIGHT * total, np.inf)


def _used(sp: _Space, path: list[int]) -> NDArray[np.float64]:
    p = np.asarray(path)
    return sp.share[:, p[:-1], p[1:]].sum(axis=1)


@lru_cache(maxsize=256)
def _moves(n: int) -> tuple[NDArray[np.int64], ...]:
    """Index arrays of every 2-opt and or-opt move on a path of ``n`` nodes (see _tighten_move)."""
    i, j = np.triu_indices(n - 1, k=2)
    lengths = [q for q in (1, 2, 3) if n - 2 >= q]
    kinds = [(q, r) for q in lengths for r in ((False,) if q == 1 else (False, True))]
    a = np.concatenate([np.arange(1, n - q) for q, _ in kinds])
    rev = np.concatenate([np.full(n - 1 - q, r) for q, r in kinds])
    b = a + np.concatenate([np.full(n - 1 - q, q) for q, _ in kinds]) - 1
    t = np.arange(n - 1)
    ok = (t[None, :] <= a[:, None] - 2) | (t[None, :] >= b[:, None] + 1)
    for arr in (i, j, a, rev, b, t, ok):
        arr.setflags(write=False)
    return i, j, a, rev, b, t, ok


def _tighten_move(sp: _Space, path: list[int]) -> list[int] | None:
    """The best 2-opt or or-opt move, as the new path, or None if none lowers the route cost.

    2-opt reverses p[i+1..j], cutting arcs (i, i+1) and (j, j+1); or-opt puts the stretch
    p[a..b] (1-3 waypoints) onto an arc (p[t], p[t+1]) it does not touch, either way round.
    """
    p = np.asarray(path)
    n = len(p)
    if n < 4:
        return None
    i, j, a, rev, b, t, ok = _moves(n)
    s = sp.share
    arc = s[:, p[:-1], p[1:]]
    used = arc.sum(axis=1)
    current = float(_cost(used))
    zero = np.zeros((len(s), 1))
    fwd = np.concatenate([zero, np.cumsum(arc, axis=1)], axis=1)
    bwd = np.concatenate([zero, np.cumsum(s[:, p[1:], p[:-1]], axis=1)], axis=1)
    after = used[:, None] + (s[:, p[i], p[j]] + s[:, p[i + 1], p[j + 1]] + bwd[:, j]
                             - bwd[:, i + 1] - arc[:, i] - arc[:, j] - fwd[:, j] + fwd[:, i + 1])
    cost2 = _priced(after)
    k2 = int(np.argmin(cost2)) if len(cost2) else -1
    removed = s[:, p[a - 1], p[b + 1]] - arc[:, a - 1] - arc[:, b]
    turned = np.where(rev, (bwd[:, b] - bwd[:, a]) - (fwd[:, b] - fwd[:, a]), 0.0)
    first = np.where(rev, p[b], p[a])
    last = np.where(rev, p[a], p[b])
    after = (used[:, None, None] + (removed + turned)[:, :, None] - arc[:, None, :]
             + s[:, p[t][None, :], first[:, None]] + s[:, last[:, None], p[t + 1][None, :]])
    cost3 = np.where(ok, _priced(after), np.inf)
    k3 = int(np.argmin(cost3))
    best2 = cost2[k2] if k2 >= 0 else np.inf
    best3 = cost3.flat[k3]
    if min(best2, best3) >= current - _TIE:
        return None
    if best2 <= best3:
        x, y = int(i[k2]), int(j[k2])
        return path[: x + 1] + path[x + 1 : y + 1][::-1] + path[y + 1 :]
    row, at = divmod(k3, n - 1)
    x, y = int(a[row]), int(b[row])
    stretch = path[x : y + 1][::-1] if rev[row] else path[x : y + 1]
    if at < x:
        return path[: at + 1] + stretch + path[at + 1 : x] + path[y + 1 :]
    return path[:x] + path[y + 1 : at + 1] + stretch + path[at + 1 :]


def _tighten(sp: _Space, path: list[int]) -> list[int]:
    """2-opt and or-opt, best move first, until neither lowers the route cost."""
    while (moved := _tighten_move(sp, path)) is not None:
        path = moved
    return path


def _outside(sp: _Space, path: list[int]) -> NDArray[np.int64]:
    inside = np.zeros(len(sp.reward), dtype=bool)
    inside[path] = True
    out = sp.pool[~inside[sp.pool]]
    if np.isfinite(sp.cap) and int(sp.original[path].sum()) >= sp.cap:
        out = out[~sp.original[out]]
    return out


def _insert(sp: _Space, path: list[int], rng: np.random.Generator | None, noise: float
            ) -> list[int]:
    """Cheapest insertions, most reward per share first (scores times random noise), while any
    fits."""
    path = list(path)
    used = _used(sp, path)
    base = _cost(used)
    while True:
        out = _outside(sp, path)
        if len(out) == 0:
            return path
        p = np.asarray(path)
        a, b = p[:-1], p[1:]
        delta = (sp.share[:, a[None, :], out[:, None]] + sp.share[:, out[:, None], b[None, :]]
                 - sp.share[:, a, b][:, None, :])
        after = used[:, None, None] + delta
        priced = _priced(after)
        fits = priced < np.inf
        if not fits.any():
            return path
        score = sp.reward[out][:, None] / (np.maximum(priced - base, 0.0) + 1e-6)
        if rng is not None and noise > 0:
            score *= rng.uniform(1.0 - noise, 1.0 + noise, size=score.shape)
        c, t = divmod(int(np.argmax(np.where(fits, score, -np.inf))), score.shape[1])
        path.insert(t + 1, int(out[c]))
        used = after[:, c, t]
        base = _cost(used)


def _swap(sp: _Space, path: list[int]) -> list[int] | None:
    """The best exchange of one route waypoint for one outside it, or None if none helps."""
    p = np.asarray(path)
    n = len(p)
    if n < 3:
        return None
    inside = np.zeros(len(sp.reward), dtype=bool)
    inside[path] = True
    out = sp.pool[~inside[sp.pool]]
    if len(out) == 0:
        return None
    if len(out) * n * n > _MAX_SWAP_CELLS:
        out = out[: max(1, _MAX_SWAP_CELLS // (n * n))]
    s = sp.share
    used = _used(sp, path)
    i = np.arange(1, n - 1)  # waypoint taken out
    removed = s[:, p[i - 1], p[i + 1]] - s[:, p[i - 1], p[i]] - s[:, p[i], p[i + 1]]
    t = np.arange(n - 1)  # the newcomer goes on arc (p[t], p[t+1]) ...
    a, b = p[t], p[t + 1]
    ins = (s[:, a[None, :], out[:, None]] + s[:, out[:, None], b[None, :]] - s[:, a, b][:, None, :])
    delta = removed[:, :, None, None] + ins[:, None, :, :]  # (3, i, out, t)
    # ... an arc that survives the removal, or the new arc p[i-1] -> p[i+1] (replace in place).
    touches = (t[None, :] == i[:, None] - 1) | (t[None, :] == i[:, None])
    in_place = (s[:, p[i - 1]][:, :, out] + s[:, :, p[i + 1]][:, out, :].transpose(0, 2, 1)
                - s[:, p[i - 1], p[i]][:, :, None] - s[:, p[i], p[i + 1]][:, :, None])
    place = t[None, :] == i[:, None] - 1
    delta = np.where(place[None, :, None, :], in_place[:, :, :, None], delta)
    valid = ~touches | place
    after = used[:, None, None, None] + delta
    gain = sp.reward[out][None, :] - sp.reward[p[i]][:, None]
    cost = _priced(after)
    ok = valid[:, None, :] & (cost < np.inf)
    if np.isfinite(sp.cap):
        kept = float(sp.original[p[1:-1]].sum())
        over = kept - sp.original[p[i]][:, None] + sp.original[out][None, :] > sp.cap
        ok &= ~over[:, :, None]
    current = float(_cost(used))
    better = ok & ((gain[:, :, None] > _TIE) | ((np.abs(gain[:, :, None]) <= _TIE)
                                                 & (cost < current - _TIE)))
    if not better.any():
        return None
    # Most reward gained first, then the cheapest route.
    key = np.where(better, gain[:, :, None] * 1e6 - cost, -np.inf)
    r, c, q = np.unravel_index(int(np.argmax(key)), key.shape)
    pos = int(i[r])
    rest = path[:pos] + path[pos + 1 :]
    at = int(t[q])
    if at == pos - 1:
        return path[:pos] + [int(out[c])] + path[pos + 1 :]
    where = at + 1 if at < pos else at  # arc (p[at], p[at+1]) in the shortened path
    return rest[:where] + [int(out[c])] + rest[where:]


def _fill(sp: _Space, path: list[int], rng: np.random.Generator | None = None,
          noise: float = 0.0) -> list[int]:
    """Insert while anything fits, tighten, and again while tightening made room."""
    while True:
        grown = _insert(sp, path, rng, noise)
        tight = _tighten(sp, grown)
        if len(grown) == len(path) and tight == grown:
            return tight
        path = tight


def _local_search(sp: _Space, path: list[int], rng: np.random.Generator | None = None,
                  noise: float = 0.0) -> list[int]:
    """Fill, then exchanges (each followed by a fill) until none helps."""
    path = _fill(sp, _tighten(sp, path), rng, noise)
    while (swapped := _swap(sp, path)) is not None:
        path = _fill(sp, _tighten(sp, swapped))
    return path


def _key(sp: _Space, path: list[int]) -> tuple[float, float]:
    return float(sp.reward[path[1:-1]].sum()), -float(_cost(_used(sp, path)))


def _force_one(sp: _Space, path: list[int], rng: np.random.Generator) -> list[int]:
    """A random outside waypoint that fits, at its cheapest place (the path if none fits)."""
    out = _outside(sp, path)
    if len(out) == 0:
        return path
    p = np.asarray(path)
    a, b = p[:-1], p[1:]
    after = _used(sp, path)[:, None, None] + (
        sp.share[:, a[None, :], out[:, None]] + sp.share[:, out[:, None], b[None, :]]
        - sp.share[:, a, b][:, None, :])
    priced = _priced(after)
    movable = np.flatnonzero((priced < np.inf).any(axis=1))
    if len(movable) == 0:
        return path
    c = int(rng.choice(movable))
    t = int(np.argmin(priced[c]))
    return path[: t + 1] + [int(out[c])] + path[t + 1 :]


def _perturb(sp: _Space, path: list[int], rng: np.random.Generator) -> list[int]:
    """Take out a few waypoints (a stretch or random ones), or now and then all of them, then
    maybe force a random one in."""
    inner = path[1:-1]
    if inner and rng.random() < _RUIN_ALL:
        inner = []
    elif inner:
        k = min(len(inner), int(rng.integers(1, max(2, len(inner) // 2) + 1)))
        if rng.random() < 0.5:
            first = int(rng.integers(0, len(inner) - k + 1))
            inner = inner[:first] + inner[first + k :]
        else:
            drop = set(rng.choice(inner, size=k, replace=False).tolist())
            inner = [v for v in inner if v not in drop]
    out = [path[0], *inner, path[-1]]
    return _force_one(sp, out, rng) if not inner or rng.random() < 0.5 else out


def search_free(problem: ReplanProblem, *, rng: np.random.Generator, stop_at_s: float,
                start: list[int] | None = None, stall: int | None = None,
                noise: float = 0.3, restart_after: int = 50) -> FreeSearchResult:
    """The best free-order route found by ``stop_at_s`` (time.perf_counter), from ``start`` (a
    feasible route) or from the empty route. Every route it returns passes ``check_route``; if
    the start->goal flight alone does not fit, the result is the empty route."""
    t0 = time.perf_counter()
    sp = _space(problem)
    path = [sp.start, *(start or []), sp.goal]
    if start and problem.check_route(start, ordered=False):
        raise ValueError(f"start route {start} is not feasible")
    if problem.check_route([], ordered=False) and not start:
        return FreeSearchResult(route=[], reward=0.0, perturbations=0, improvements=0,
                                stop_reason="complete", runtime_s=time.perf_counter() - t0)
    current = _local_search(sp, path)
    best, best_key = current, _key(sp, current)
    current_key = best_key
    perturbations = improvements = since_best = 0
    reason = "deadline"
    while True:
        if len(best) - 2 == len(sp.pool):
            reason = "complete"
            break
        if time.perf_counter() >= stop_at_s:
            break
        if stall is not None and since_best >= stall:
            reason = "stall"
            break
        perturbations += 1
        trial = _fill(sp, _perturb(sp, current, rng), rng, noise)
        trial_key = _key(sp, trial)
        if trial_key[0] >= current_key[0] - _TIE:
            # Only a promising route is worth the exchanges.
            trial = _local_search(sp, trial)
            trial_key = _key(sp, trial)
        if trial_key > best_key:
            best, best_key, since_best = trial, trial_key, 0
            improvements += 1
        else:
            since_best += 1
        worse = current_key[0] - trial_key[0]
        if trial_key >= current_key or (
                worse > 0 and rng.random() < np.exp(-worse / max(_TEMPERATURE * best_key[0], 1e-12))):
            current, current_key = trial, trial_key
        if since_best and since_best % restart_after == 0:
            current, current_key = best, best_key
    route = best[1:-1]
    if problem.check_route(route, ordered=False):
        # Shares are checked with the same slack as check_route; this guards the rounding.
        route = start or []
    return FreeSearchResult(route=route, reward=problem.route_reward(route),
                            perturbations=perturbations, improvements=improvements,
                            stop_reason=reason, runtime_s=time.perf_counter() - t0)
