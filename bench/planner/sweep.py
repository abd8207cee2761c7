"""`gcs bench sweep`: the paper's GA performance sweep (section 5.2, Tables 3-4, Figures 7-9).

Population {100, 250, 500, 1000, 1500, 2000} x generations {25, 50, ..., 200} x repeats on one
scenario, GA with the paper's full modifications but no early stop (ABC: every run does all its
generations, as the sweep measures generations against time). Also the reward's sensitivity to
the cutoff c (section 6.1).
"""

from __future__ import annotations

import statistics
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gcs.replan.build import build_problem, situation_from_scenario
from gcs.replan.exact import solve_exact
from gcs.replan.ga import GAParams, Mods, solve_ga
from missions.loader import load_scenario

POPULATIONS = (100, 250, 500, 1000, 1500, 2000)
GENERATIONS = (25, 50, 75, 100, 125, 150, 175, 200)
CUTOFFS_M = (10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 60.0, 100.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class Cell:
    population: int
    generations: int
    repeats: int
    mean_time_s: float
    median_time_s: float
    mean_reward: float

    def to_json(self) -> dict[str, float | int]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def sweep(scenario_name: str, *, repeats: int, mods: str = "ABC",
          populations: tuple[int, ...] = POPULATIONS, generations: tuple[int, ...] = GENERATIONS,
          progress: Callable[[], None] | None = None) -> dict[str, object]:
    scenario = load_scenario(scenario_name)
    problem = build_problem(scenario, situation_from_scenario(scenario)).problem
    cutoff = scenario.replanning.cutoff_m
    parsed = Mods.parse(mods)
    cells = []
    for pop in populations:
        for gens in generations:
            params = GAParams(population_size=pop, generations=gens, cutoff_m=cutoff)
            times, rewards = [], []
            for seed in range(repeats):
                res = solve_ga(problem, params=params, mods=parsed,
                               rng=np.random.default_rng(seed))
                times.append(res.runtime_s)
                rewards.append(res.reward if res.feasible else 0.0)
                if progress is not None:
                    progress()
            cells.append(Cell(population=pop, generations=gens, repeats=repeats,
                              mean_time_s=statistics.fmean(times),
                              median_time_s=statistics.median(times),
                              mean_reward=statistics.fmean(rewards)))
    space = problem.within_cutoff(cutoff) if "A" in str(parsed) else problem
    optimum = solve_exact(space, order="ordered", time_limit_s=120.0).reward
    return {"scenario": scenario.name, "mods": str(parsed), "repeats": repeats,
            "optimum": optimum, "cells": [c.to_json() for c in cells]}


def best_under(result: dict[str, object], *, time_limit_s: float, top: int = 5
               ) -> list[dict[str, float | int]]:
    """Table 3's rows: the settings under the time limit with the highest mean reward."""
    cells = [c for c in result["cells"] if c["mean_time_s"] < time_limit_s]  # type: ignore[union-attr]
    cells.sort(key=lambda c: (-c["mean_reward"], c["mean_time_s"]))
    return cells[:top]


def cutoff_sensitivity(scenario_name: str, *, repeats: int,
                       cutoffs_m: tuple[float, ...] = CUTOFFS_M) -> list[dict[str, float]]:
    """Reward, time and candidate count against the cutoff c, with the optimum over each set."""
    scenario = load_scenario(scenario_name)
    problem = build_problem(scenario, situation_from_scenario(scenario)).problem
    rows = []
    for c in cutoffs_m:
        reduced = problem.within_cutoff(c)
        params = GAParams(cutoff_m=c)
        runs = [solve_ga(problem, params=params, mods=Mods.parse("ABCD"),
                         rng=np.random.default_rng(seed)) for seed in range(repeats)]
        rows.append({
            "cutoff_m": c, "candidates": len(reduced.candidates),
            "mean_reward": statistics.fmean(r.reward for r in runs),
            "mean_time_s": statistics.fmean(r.runtime_s for r in runs),
            "optimum": solve_exact(reduced, order="ordered", time_limit_s=120.0).reward,
        })
    return rows
