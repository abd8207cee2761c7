"""GA runtime benchmark: Table 1 parameters, mods ABC (no early stop: all 100 generations) beside
vanilla, interleaved in one run so both see the same machine load.

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 taskset -c 0 .venv/bin/python bench/bench_ga.py
    .venv/bin/python bench/bench_ga.py --pin 0 --scenario harder --trials ABC,vanilla,ABCD
    .venv/bin/python bench/bench_ga.py --problem exported.json --runs 11

Prints a table and writes JSON (default out/bench_ga.json). The exact ordered optimum over the
same candidates, when the exact solver is available, gives each trial's reward gap.
"""

from __future__ import annotations

import os

# Before numpy loads: one BLAS thread, so the figure stands for one core.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs.replan.ga import GAParams, Mods, solve_ga  # noqa: E402
from gcs.replan.problem import ReplanProblem  # noqa: E402


def _load(args: argparse.Namespace) -> tuple[str, ReplanProblem]:
    if args.problem:
        path = Path(args.problem)
        return path.name, ReplanProblem.from_json(json.loads(path.read_text()))
    from gcs.replan.build import build_problem, situation_from_scenario
    from missions.loader import load_scenario

    scenario = load_scenario(args.scenario)
    return args.scenario, build_problem(scenario, situation_from_scenario(scenario)).problem


def _optimum(problem: ReplanProblem, mods: Mods, params: GAParams) -> float | None:
    try:
        from gcs.replan.exact import solve_exact
    except ImportError:
        return None
    search = problem.within_cutoff(params.cutoff_m) if mods.cutoff else problem
    result = solve_exact(search, order="ordered", time_limit_s=60.0)
    return result.reward if result.optimal else None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="default")
    parser.add_argument("--problem", help="a ReplanProblem.to_json export (overrides --scenario)")
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--trials", default="ABC,vanilla",
                        help="comma-separated mods; the first is the one held to the 1 s budget")
    parser.add_argument("--budget-s", type=float, default=1.0)
    parser.add_argument("--out", default="out/bench_ga.json")
    parser.add_argument("--pin", type=int, metavar="CPU",
                        help="pin this process to one CPU (instead of taskset -c CPU)")
    args = parser.parse_args(argv)
    if args.pin is not None:
        os.sched_setaffinity(0, {args.pin})
    name, problem = _load(args)
    params = GAParams()
    trials = [Mods.parse(t) for t in args.trials.split(",")]
    # Warm-up: first-call costs (imports, allocator) do not belong to any trial.
    solve_ga(problem, params=GAParams(population_size=50, generations=2), mods=trials[0],
             rng=np.random.default_rng(0))
    runs: dict[str, list[dict[str, float]]] = {str(m): [] for m in trials}
    for seed in range(args.runs):
        for mods in trials:
            r = solve_ga(problem, params=params, mods=mods, rng=np.random.default_rng(seed))
            runs[str(mods)].append({"seed": seed, "runtime_s": r.runtime_s, "reward": r.reward,
                                    "generations": r.generations, "feasible": r.feasible})
    rows = []
    for mods in trials:
        rs = runs[str(mods)]
        optimum = _optimum(problem, mods, params)
        med_r = statistics.median(x["reward"] for x in rs)
        rows.append({
            "mods": str(mods),
            "median_runtime_s": statistics.median(x["runtime_s"] for x in rs),
            "min_runtime_s": min(x["runtime_s"] for x in rs),
            "max_runtime_s": max(x["runtime_s"] for x in rs),
            "median_reward": med_r,
            "min_reward": min(x["reward"] for x in rs),
            "exact_ordered_optimum": optimum,
            "median_gap": None if not optimum else (optimum - med_r) / optimum,
            "median_generations": statistics.median(x["generations"] for x in rs),
            "runs": rs,
        })
    head = rows[0]["median_runtime_s"]
    for row in rows:
        row["runtime_ratio_to_first"] = row["median_runtime_s"] / head
    print(f"problem {name}: {problem.n} nodes, {len(problem.candidates)} candidates; "
          f"population {params.population_size}, {params.generations} generations, "
          f"{args.runs} runs; affinity {sorted(os.sched_getaffinity(0))}")
    print(f"{'mods':8} {'median s':>9} {'min s':>7} {'max s':>7} {'x first':>8} {'reward':>7} "
          f"{'min':>5} {'optimum':>8} {'gens':>5}")
    for row in rows:
        opt = "-" if row["exact_ordered_optimum"] is None else f"{row['exact_ordered_optimum']:g}"
        print(f"{row['mods']:8} {row['median_runtime_s']:9.3f} {row['min_runtime_s']:7.3f} "
              f"{row['max_runtime_s']:7.3f} {row['runtime_ratio_to_first']:8.2f} "
              f"{row['median_reward']:7g} {row['min_reward']:5g} {opt:>8} "
              f"{row['median_generations']:5g}")
    ok = rows[0]["median_runtime_s"] <= args.budget_s
    print(f"{rows[0]['mods']} median {rows[0]['median_runtime_s']:.3f} s "
          f"{'<=' if ok else '>'} budget {args.budget_s} s")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({
        "problem": name, "nodes": problem.n, "candidates": len(problem.candidates),
        "params": {"population_size": params.population_size, "generations": params.generations},
        "cpu_affinity": sorted(os.sched_getaffinity(0)), "machine": platform.processor()
        or platform.machine(), "python": platform.python_version(), "numpy": np.__version__,
        "budget_s": args.budget_s, "within_budget": ok, "trials": rows,
    }, indent=2))
    print(f"wrote {out}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
