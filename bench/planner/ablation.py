"""`gcs bench ablation`: the paper's Table 2 protocol, plus each trial's gap to the proven optimum.

Trials 1-10 (vanilla, A, B, C, D, E, AB, ABC, ABCD, ABCDE), ``runs`` seeds each, at Table 1
parameters and optionally at further budgets (population x generations) in the same run, so that
trials are compared under the same machine load. The exact optimum is computed over the same node
set as the trial: the cutoff set when the trial has A, every waypoint otherwise.
"""

from __future__ import annotations

import json
import statistics
from collections.abc import Callable
from dataclasses import dataclass
from dataclasses import replace
from pathlib import Path

from gcs.planning import plan
from gcs.replan.ga import GAParams
from gcs.replan.build import build_problem, situation_from_scenario
from gcs.replan.exact import solve_exact
from missions.loader import load_scenario

TRIALS = ("vanilla", "A", "B", "C", "D", "E", "AB", "ABC", "ABCD", "ABCDE")
TABLE_1 = (1000, 100)


def parse_budget(text: str) -> tuple[int, int]:
    """``"1000x100"`` -> (population, generations)."""
    try:
        pop, gens = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise ValueError(f"a budget is POPULATIONxGENERATIONS, e.g. 100x25, got {text!r}") from None
    if pop < 2 or gens < 1:
        raise ValueError(f"budget {text!r}: population >= 2 and generations >= 1")
    return pop, gens


@dataclass(frozen=True, slots=True, kw_only=True)
class TrialRow:
    trial: int
    mods: str
    population: int
    generations: int
    runs: int
    mean_time_s: float
    median_time_s: float
    mean_reward: float
    median_reward: float
    no_solution: int
    optimum: float
    mean_gap: float
    median_gap: float

    def to_json(self) -> dict[str, object]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def run_ablation(scenario_name: str, *, runs: int, trials: tuple[str, ...] = TRIALS,
                 budgets: tuple[tuple[int, int], ...] = (TABLE_1,),
                 progress: Callable[[str, int], None] | None = None) -> dict[str, object]:
    """One row per (budget, trial); seeds 0..runs-1; Table 1 parameters apart from the budget."""
    scenario = load_scenario(scenario_name)
    problem = build_problem(scenario, situation_from_scenario(scenario)).problem
    cutoff = scenario.replanning.cutoff_m
    optimum = {
        "all": solve_exact(problem, order="ordered", time_limit_s=120.0),
        "cutoff": solve_exact(problem.within_cutoff(cutoff), order="ordered", time_limit_s=120.0),
    }
    base = GAParams(cutoff_m=cutoff)
    rows = []
    for pop, gens in budgets:
        params = replace(base, population_size=pop, generations=gens)
        for k, mods in enumerate(trials, start=1):
            rewards, times, missing = [], [], 0
            for seed in range(runs):
                out = plan(problem, solver="ga", mods=mods, seed=seed, params=params)
                rewards.append(out.reward if out.feasible else 0.0)
                times.append(out.runtime_s)
                missing += 0 if (out.feasible and out.waypoints) else 1
                if progress is not None:
                    progress(mods, seed)
            ref = optimum["cutoff" if "A" in mods else "all"].reward
            rows.append(TrialRow(
                trial=k, mods=mods, population=pop, generations=gens, runs=runs,
                mean_time_s=statistics.fmean(times), median_time_s=statistics.median(times),
                mean_reward=statistics.fmean(rewards), median_reward=statistics.median(rewards),
                no_solution=missing, optimum=ref,
                mean_gap=(ref - statistics.fmean(rewards)) / ref,
                median_gap=(ref - statistics.median(rewards)) / ref,
            ))
    return {
        "scenario": scenario.name, "runs": runs,
        "optimum_all_nodes": optimum["all"].reward, "optimum_all_proven": optimum["all"].optimal,
        "optimum_cutoff": optimum["cutoff"].reward,
        "optimum_cutoff_proven": optimum["cutoff"].optimal, "cutoff_m": cutoff,
        "trials": [r.to_json() for r in rows],
    }


def markdown(result: dict[str, object]) -> str:
    lines = [f"Ablation on `{result['scenario']}`, {result['runs']} runs per trial "
             f"(Table 1 parameters; optimum over all nodes {result['optimum_all_nodes']:g}, "
             f"over the {result['cutoff_m']:g} m cutoff set {result['optimum_cutoff']:g}).", "",
             "| ID | method | pop x gen | mean time s | median time s | mean reward | "
             "median reward | no solution | optimum (same nodes) | median gap | mean gap |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["trials"]:  # type: ignore[union-attr]
        lines.append(f"| {r['trial']} | {r['mods']} | {r['population']}x{r['generations']} | "
                     f"{r['mean_time_s']:.3f} | {r['median_time_s']:.3f} | "
                     f"{r['mean_reward']:.2f} | {r['median_reward']:g} | {r['no_solution']} | "
                     f"{r['optimum']:g} | {r['median_gap']:.2%} | {r['mean_gap']:.2%} |")
    return "\n".join(lines) + "\n"


def write(result: dict[str, object], out_dir: Path, stem: str) -> tuple[Path, Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    j, m = out_dir / f"{stem}.json", out_dir / f"{stem}.md"
    j.write_text(json.dumps(result, indent=1))
    m.write_text(markdown(result))
    return j, m
