"""Scale benchmark: the replanning problem's build and the shipped planner on 53, 200 and 800
waypoints (the `default`, `district` and `city` scenarios), against the best known plan.

    .venv/bin/python bench/bench_scale.py                      # all three, about 5 minutes
    .venv/bin/python bench/bench_scale.py --scenarios district --exact-limit 60

Per scenario, from its one-shot replan point (what `gcs plan` solves):
- build: the environment's visibility graph and all-pairs resources, cold (empty cache) and warm
  (cached graph: what every request after a daemon's warm-up pays), median of ``--rounds``, in
  wall and in CPU seconds (on shared cores the wall time follows the load);
  the cached graph's size and the peak memory traced during a cold build;
- the shipped planner (`gcs plan` defaults: beam+ga, mods ABCD, the scenario's 1.5 s deadline),
  seeds 0..``--seeds``-1: reward, search time (median and longest) and generations, medians;
  wide+ga (beam+ga with a second beam over every candidate beyond the cutoff) and the paper's
  GA alone (solver ga, ABCD) the same way;
- the exact solver over the cutoff set with ``--exact-limit`` (proved optimal or not, as it
  reports) and the best known: the best plan of any solver in the run (wide+ga's and vanilla's
  plans may hold alternates beyond the cutoff, so it may beat the cutoff set's optimum); every plan re-checked
  from scratch;
- the paper's ablation at Table 1: the GA vanilla against ABCD at the same deadline and seeds.
Prints a table and writes JSON (default out/bench_scale.json).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs.planning import PlanOutcome, plan  # noqa: E402
from gcs.replan.build import BuiltProblem, build_problem, situation_from_scenario  # noqa: E402
from gcs.solvers import DEFAULT_SOLVER  # noqa: E402
from missions.graph import clear_static_cache  # noqa: E402
from missions.loader import load_scenario  # noqa: E402
from missions.scenario import Scenario  # noqa: E402
from missions.visibility import static_graph  # noqa: E402


def _build(scenario: Scenario) -> tuple[BuiltProblem, float, float]:
    """The problem, the wall seconds and the CPU seconds its build took."""
    t0, c0 = time.perf_counter(), time.process_time()
    built = build_problem(scenario, situation_from_scenario(scenario))
    return built, time.perf_counter() - t0, time.process_time() - c0


def measure_build(scenario: Scenario, rounds: int) -> dict[str, float]:
    cold, warm, cold_cpu, warm_cpu = [], [], [], []
    for _ in range(rounds):
        clear_static_cache()
        _, wall_s, cpu_s = _build(scenario)
        cold.append(wall_s)
        cold_cpu.append(cpu_s)
        _, wall_s, cpu_s = _build(scenario)
        warm.append(wall_s)
        warm_cpu.append(cpu_s)
    clear_static_cache()
    tracemalloc.start()
    _build(scenario)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return {"build_cold_s": statistics.median(cold), "build_warm_s": statistics.median(warm),
            "build_cold_cpu_s": statistics.median(cold_cpu),
            "build_warm_cpu_s": statistics.median(warm_cpu),
            "graph_mb": static_graph(scenario.environment).nbytes / 1e6,
            "cold_peak_mb": peak / 1e6}


def _checked(scenario: Scenario, result: PlanOutcome) -> float:
    """The plan's reward, re-checked against the limits from scratch (0 if it fails)."""
    built = build_problem(scenario, situation_from_scenario(scenario))
    problem = built.problem
    index = {nid: i for i, nid in enumerate(problem.node_ids)}
    route = [index[w] for w in result.waypoints]
    if problem.check_route(route, ordered=result.order == "ordered"):
        return 0.0
    return float(problem.route_reward(route))


def measure_planner(scenario: Scenario, built: BuiltProblem, *, solver: str, mods: str,
                    seeds: int) -> dict[str, object]:
    runs = [plan(built.problem, solver=solver, mods=mods, seed=seed,
                 deadline_s=scenario.replanning.deadline_s, cutoff_m=scenario.replanning.cutoff_m)
            for seed in range(seeds)]
    return {"rewards": [_checked(scenario, r) for r in runs],
            "search_s": statistics.median(r.runtime_s for r in runs),
            "search_max_s": max(r.runtime_s for r in runs),
            "generations": statistics.median(r.generations or 0 for r in runs)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", default=["default", "district", "city"])
    ap.add_argument("--rounds", type=int, default=3, help="cold/warm builds per scenario")
    ap.add_argument("--seeds", type=int, default=5, help="GA seeds per variant")
    ap.add_argument("--exact-limit", type=float, default=300.0, metavar="S",
                    help="the exact solver's time limit for the best known plan")
    ap.add_argument("--out", type=Path, default=Path("out/bench_scale.json"))
    args = ap.parse_args()
    rows = []
    for name in args.scenarios:
        scenario = load_scenario(name)
        built, _, _ = _build(scenario)
        row: dict[str, object] = {"scenario": name, "nodes": len(built.problem.node_ids),
                                  **measure_build(scenario, args.rounds)}
        shipped = measure_planner(scenario, built, solver=DEFAULT_SOLVER, mods="ABCD",
                                  seeds=args.seeds)
        wide = measure_planner(scenario, built, solver="wide+ga", mods="ABCD", seeds=args.seeds)
        ga = measure_planner(scenario, built, solver="ga", mods="ABCD", seeds=args.seeds)
        vanilla = measure_planner(scenario, built, solver="ga", mods="vanilla", seeds=args.seeds)
        exact = plan(built.problem, solver="exact", deadline_s=args.exact_limit,
                     cutoff_m=scenario.replanning.cutoff_m)
        best = max(_checked(scenario, exact) if exact.feasible else 0.0,
                   *shipped["rewards"], *wide["rewards"], *ga["rewards"], *vanilla["rewards"])  # type: ignore[arg-type]
        row.update(shipped=shipped, wide=wide, ga=ga, vanilla=vanilla, exact_reward=exact.reward,
                   exact_optimal=bool(exact.optimal), exact_s=exact.runtime_s, best_known=best,
                   **{f"{k}_share_of_best": statistics.median(v["rewards"]) / best  # type: ignore[arg-type]
                      if best else float("nan")
                      for k, v in (("shipped", shipped), ("wide", wide), ("ga", ga),
                                   ("vanilla", vanilla))})
        rows.append(row)
        print(f"{name}: done", file=sys.stderr, flush=True)
    header = ("scenario", "nodes", "build cold s (CPU)", "build warm s (CPU)", "graph MB",
              "cold peak MB",
              f"{DEFAULT_SOLVER} reward (median)", "search s (max)", "gens",
              "wide+ga reward (median)", "search s (max)", "GA ABCD reward", "GA gens", "vanilla reward (median)",
              "exact, cutoff set", "exact s", "best known", f"{DEFAULT_SOLVER} / best",
              "wide+ga / best", "GA / best")
    print(" | ".join(header))
    for r in rows:
        sh, wi, ga, va = r["shipped"], r["wide"], r["ga"], r["vanilla"]
        proof = "optimal" if r["exact_optimal"] else "not proved"
        print(" | ".join([
            str(r["scenario"]), str(r["nodes"]),
            f"{r['build_cold_s']:.2f} ({r['build_cold_cpu_s']:.2f})",
            f"{r['build_warm_s']:.2f} ({r['build_warm_cpu_s']:.2f})",
            f"{r['graph_mb']:.1f}", f"{r['cold_peak_mb']:.0f}",
            f"{statistics.median(sh['rewards']):.0f} {sh['rewards']}",  # type: ignore[index]
            f"{sh['search_s']:.2f} ({sh['search_max_s']:.2f})",  # type: ignore[index]
            f"{sh['generations']:.0f}",  # type: ignore[index]
            f"{statistics.median(wi['rewards']):.0f} {wi['rewards']}",  # type: ignore[index]
            f"{wi['search_s']:.2f} ({wi['search_max_s']:.2f})",  # type: ignore[index]
            f"{statistics.median(ga['rewards']):.0f} {ga['rewards']}",  # type: ignore[index]
            f"{ga['generations']:.0f}",  # type: ignore[index]
            f"{statistics.median(va['rewards']):.0f} {va['rewards']}",  # type: ignore[index]
            f"{r['exact_reward']:.0f} ({proof})", f"{r['exact_s']:.1f}", f"{r['best_known']:.0f}",
            f"{r['shipped_share_of_best']:.1%}", f"{r['wide_share_of_best']:.1%}",
            f"{r['ga_share_of_best']:.1%}"]))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"machine": platform.platform(), "cpus": os.cpu_count(),
                                    "rows": rows}, indent=1, default=float))
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
