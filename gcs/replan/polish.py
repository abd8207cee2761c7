"""Our improvement on the paper: a local search that polishes the GA's best plan.

Neighbourhood of a plan (a mask over the ordered candidates): add one waypoint, drop one, swap one
for another, and swap one for two of the free candidates nearest it in the order (all of them on a
mission of up to 2 x PAIR_WINDOW free candidates). The whole neighbourhood is scored at once with
the GA's vectorised evaluator; the best feasible neighbour is taken while it raises the reward (or
keeps it and leaves more margin on the tightest resource). The order property holds by
construction. A wall-clock stop time ends the search between rounds with the best plan so far.
"""

from __future__ import annotations

import time
from itertools import combinations

import numpy as np

from gcs.replan.ga.evaluate import Masks, Space, evaluate, make_space
from gcs.replan.problem import ReplanProblem

_TIE = 1e-9
PAIR_WINDOW = 32  # a 1-for-2 exchange takes two of the 2 x this many free candidates nearest


def _past(stop_at_s: float | None) -> bool:
    return stop_at_s is not None and time.perf_counter() >= stop_at_s


def _near_pairs(chosen_one: int, free: np.ndarray) -> np.ndarray:
    """Pairs of free candidates among the 2 x PAIR_WINDOW nearest ``chosen_one`` in the order."""
    if len(free) > 2 * PAIR_WINDOW:
        near = np.sort(free[np.argsort(np.abs(free - chosen_one), kind="stable")[:2 * PAIR_WINDOW]])
    else:
        near = free
    return np.array(list(combinations(near, 2)), dtype=np.int64).reshape(-1, 2)


def neighbourhood(mask: np.ndarray) -> Masks:
    """Every plan one add, drop, 1-for-1 or 1-for-2 exchange away from ``mask``."""
    m = len(mask)
    chosen = np.flatnonzero(mask)
    free = np.flatnonzero(~mask)
    moves: list[np.ndarray] = []
    flips = np.tile(mask, (m, 1))
    flips[np.arange(m), np.arange(m)] ^= True
    moves.append(flips)
    if len(chosen) and len(free):
        out_i, in_j = np.meshgrid(chosen, free, indexing="ij")
        swaps = np.tile(mask, (out_i.size, 1))
        rows = np.arange(out_i.size)
        swaps[rows, out_i.ravel()] = False
        swaps[rows, in_j.ravel()] = True
        moves.append(swaps)
    if len(chosen) and len(free) >= 2:
        per_out = [_near_pairs(int(i), free) for i in chosen]
        out_i = np.repeat(chosen, [len(p) for p in per_out])
        pair = np.concatenate(per_out)
        two = np.tile(mask, (len(out_i), 1))
        rows = np.arange(len(out_i))
        two[rows, out_i] = False
        two[rows, pair[:, 0]] = True
        two[rows, pair[:, 1]] = True
        moves.append(two)
    return np.concatenate(moves)


def polish_mask(space: Space, mask: np.ndarray, *, max_rounds: int = 50,
                stop_at_s: float | None = None) -> np.ndarray:
    current = mask.copy()
    ev = evaluate(space, current[None])
    reward, util = float(ev.fitness[0]), float(ev.utilisation[0])
    for _ in range(max_rounds):
        if _past(stop_at_s):
            break
        cand = neighbourhood(current)
        ev = evaluate(space, cand)
        ok = np.flatnonzero(ev.feasible)
        if len(ok) == 0:
            break
        better = ok[(ev.fitness[ok] > reward + _TIE) | (
            (np.abs(ev.fitness[ok] - reward) <= _TIE) & (ev.utilisation[ok] < util - 1e-6))]
        if len(better) == 0:
            break
        top = ev.fitness[better].max()
        ties = better[ev.fitness[better] >= top - _TIE]
        k = int(ties[np.argmin(ev.utilisation[ties])])
        current = cand[k].copy()
        reward, util = float(ev.fitness[k]), float(ev.utilisation[k])
    return current


def refill(space: Space, mask: np.ndarray) -> np.ndarray:
    """Add waypoints one at a time, cheapest in the tightest resource first, while any fits."""
    current = mask.copy()
    while not current.all():
        free = np.flatnonzero(~current)
        cand = np.tile(current, (len(free), 1))
        cand[np.arange(len(free)), free] = True
        ev = evaluate(space, cand)
        ok = np.flatnonzero(ev.feasible)
        if len(ok) == 0:
            break
        gain = ev.fitness[ok] / np.maximum(ev.utilisation[ok], 1e-9)
        current = cand[ok[int(np.argmax(gain))]].copy()
    return current


def ruin_and_recreate(space: Space, mask: np.ndarray, *, stop_at_s: float | None = None
                      ) -> np.ndarray:
    """Drop each chosen waypoint in turn, refill, polish; keep the best plan found.

    Reaches plans that trade one original for several cheap alternates, which the GA seeded
    with originals (modification B) rarely leaves once its population has converged.
    """
    best = polish_mask(space, mask, stop_at_s=stop_at_s)
    ev = evaluate(space, best[None])
    best_key = (float(ev.fitness[0]), -float(ev.utilisation[0]))
    for i in np.flatnonzero(best.copy()):
        if _past(stop_at_s):
            break
        trial = best.copy()
        trial[i] = False
        trial = polish_mask(space, refill(space, trial), stop_at_s=stop_at_s)
        ev = evaluate(space, trial[None])
        if not ev.feasible[0]:
            continue
        key = (float(ev.fitness[0]), -float(ev.utilisation[0]))
        if key[0] > best_key[0] + _TIE or (abs(key[0] - best_key[0]) <= _TIE
                                           and key[1] > best_key[1] + 1e-6):
            best, best_key = trial, key
    return best


def polish_route(problem: ReplanProblem, route: list[int], *, stop_at_s: float | None = None
                 ) -> list[int]:
    """A route at least as good as ``route`` (same problem, ordered): locally optimal, or the
    best found by ``stop_at_s`` (time.perf_counter)."""
    space = make_space(problem)
    column = {int(n): j for j, n in enumerate(space.nodes)}
    mask = np.zeros(space.m, dtype=bool)
    mask[[column[i] for i in route]] = True
    return space.route(ruin_and_recreate(space, mask, stop_at_s=stop_at_s))
