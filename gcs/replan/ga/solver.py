"""The GA's entry point: Algorithm 4 on the trajectory order, or (free order) on tour orders."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Literal

import numpy as np

from gcs.replan.ga.evaluate import make_space
from gcs.replan.ga.evolve import Run, evolve
from gcs.replan.ga.free_order import giant_tour_order, improve_route, order_around
from gcs.replan.ga.mods import Mods
from gcs.replan.ga.params import GAParams
from gcs.replan.ga.result import GAResult, GenerationStats
from gcs.replan.problem import ReplanProblem

# Free order: GA rounds, each over the order the previous round's best plan defines.
FREE_ROUNDS = 4


def solve_ga(
    problem: ReplanProblem,
    *,
    params: GAParams = GAParams(),  # noqa: B008 - frozen, so a shared default is safe
    mods: Mods = Mods.parse("ABCD"),  # noqa: B008
    rng: np.random.Generator,
    deadline_s: float | None = None,
    max_generations: int | None = None,
    on_generation: Callable[[GenerationStats], None] | None = None,
    order: Literal["ordered", "free"] = "ordered",
    seed_routes: Sequence[Sequence[int]] = (),
) -> GAResult:
    """Run the GA; anytime: at ``deadline_s`` (wall clock, checked between generations) it returns
    the best so far. ``max_generations`` caps theta_N. Same rng state => same result.

    ``order="free"`` (not in the paper; for instances without a trajectory order, such as the
    classic OP): up to FREE_ROUNDS runs, the first over a giant tour of all candidates, each later
    one over the previous best plan with the other candidates inserted where they cost least.
    Every round's best plan gets its visiting order 2-opted and is filled by cheapest insertion;
    rounds stop when one does not improve. Its route is checked with ``ordered=False``.

    ``seed_routes`` (ordered only): routes over the candidates the GA searches (after the
    cutoff) that take the first places of its initial population.
    """
    if order not in ("ordered", "free"):
        raise ValueError(f"order must be 'ordered' or 'free', got {order!r}")
    if seed_routes and order != "ordered":
        raise ValueError("seed_routes apply to the ordered GA only")
    t0 = time.perf_counter()
    search = problem.within_cutoff(params.cutoff_m) if mods.cutoff else problem
    n_gen = params.generations if max_generations is None else min(params.generations,
                                                                   max_generations)

    def run(p: ReplanProblem, first: int, seeds: Sequence[Sequence[int]] = ()
            ) -> tuple[Run, list[int]]:
        space = make_space(p)
        out = evolve(space, params=params, mods=mods, rng=rng, t0=t0, deadline_s=deadline_s,
                     n_gen=n_gen, first_generation=first, on_generation=on_generation,
                     seeds=space.masks(seeds) if seeds else None)
        return out, [] if out.best is None else space.route(out.best.mask)

    if order == "ordered":
        result, route = run(search, 1, seed_routes)
        runs = [result]
    else:
        runs, route, rank = [], [], giant_tour_order(search)
        for _ in range(FREE_ROUNDS):
            result, found = run(replace(search, order=rank), 1 + sum(len(r.history) for r in runs))
            runs.append(result)
            found = improve_route(search, found) if result.best is not None else found
            better = len(runs) == 1 or search.route_reward(found) > search.route_reward(route)
            if better:
                route = found
            if not better or result.stop_reason == "deadline":
                break
            rank = order_around(search, route)
    history = tuple(s for r in runs for s in r.history)
    return GAResult(
        route=route, reward=problem.route_reward(route), resources=problem.route_resources(route),
        feasible=not problem.check_route(route, ordered=order == "ordered"),
        generations=len(history), runtime_s=time.perf_counter() - t0,
        restarts=sum(r.restarts for r in runs), target_fitness=runs[0].target,
        stop_reason=runs[-1].stop_reason, mods=str(mods), history=history,
    )
