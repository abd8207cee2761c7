"""`gcs bench anytime`: reward against runtime up to 30 s, like the paper's Figure 3.

The GA runs without early stop and with a generation cap high enough that the deadline ends it;
the best-so-far reward is read after every generation. The exact optimum is drawn as a line.
With ``pin_core`` the process is pinned to one core (the stand-in for the paper's dual-core
embedded board: what one core of this machine can do).
"""

from __future__ import annotations

import os
import statistics
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gcs.replan.build import build_problem, situation_from_scenario
from gcs.replan.exact import solve_exact
from gcs.replan.ga import GAParams, GenerationStats, Mods, solve_ga
from missions.loader import load_scenario

CHECKPOINTS_S = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 30.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class AnytimeCurve:
    mods: str
    pinned_core: int | None
    checkpoints_s: tuple[float, ...]
    median_reward: tuple[float, ...]
    min_reward: tuple[float, ...]


def pin_to_core(core: int) -> None:
    os.sched_setaffinity(0, {core})


def anytime_curve(scenario_name: str, *, mods: str, seeds: int, horizon_s: float,
                  pinned_core: int | None = None,
                  progress: Callable[[], None] | None = None) -> tuple[AnytimeCurve, float]:
    scenario = load_scenario(scenario_name)
    problem = build_problem(scenario, situation_from_scenario(scenario)).problem
    parsed = Mods.parse(mods)
    space = problem.within_cutoff(scenario.replanning.cutoff_m) if "A" in str(parsed) else problem
    optimum = solve_exact(space, order="ordered", time_limit_s=120.0).reward
    checkpoints = tuple(c for c in CHECKPOINTS_S if c <= horizon_s)
    per_seed = []
    params = GAParams(cutoff_m=scenario.replanning.cutoff_m, generations=10**6)
    for seed in range(seeds):
        trace: list[tuple[float, float]] = []

        def record(stats: GenerationStats, trace: list[tuple[float, float]] = trace) -> None:
            trace.append((stats.elapsed_s, stats.best_fitness))

        solve_ga(problem, params=params, mods=parsed, rng=np.random.default_rng(seed),
                 deadline_s=horizon_s, on_generation=record)
        times = np.array([t for t, _ in trace])
        best = np.maximum.accumulate(np.array([f for _, f in trace]))
        per_seed.append([float(best[times <= c].max()) if np.any(times <= c) else 0.0
                         for c in checkpoints])
        if progress is not None:
            progress()
    arr = np.array(per_seed)
    curve = AnytimeCurve(mods=str(parsed), pinned_core=pinned_core, checkpoints_s=checkpoints,
                         median_reward=tuple(float(statistics.median(col)) for col in arr.T),
                         min_reward=tuple(float(col.min()) for col in arr.T))
    return curve, optimum
