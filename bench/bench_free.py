"""Free-order benchmark: our planner (pyvrp+ls) against PyVRP and OR-Tools at the same time
limits, in one run, on the 49 classic Tsiligirides instances (gap to the best known solution)
and on the shipped scenarios over all their nodes (gap to the exact solver's proven optimum).

    UAV_REPLAN_OP_DATA=DIR .venv/bin/python bench/bench_free.py
    .venv/bin/python bench/bench_free.py --time-limits 1 --seeds 0 --instances '*_1_*'

Per time limit and seed, every instance is solved by each solver in turn (so all of them see the
same machine load). OR-Tools has no seed: it runs once per time limit. Every route is re-checked
from scratch against all three limits (and the originals cap); an infeasible one counts as no
solution (gap 100 %). The table gives, per solver and limit, the median over seeds of the mean
gap and of the number of optimal instances (and each seed's values), and for ours which stage
improved the best route. Prints the tables and writes JSON (default out/bench_free.json).
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
# The classic OP instances are not shipped: they are read from $UAV_REPLAN_OP_DATA.

import numpy as np
import pyvrp  # noqa: F401 - loaded before any clock starts
from ortools.constraint_solver import pywrapcp  # noqa: F401

from bench.planner.ortools_baseline import solve_ortools
from gcs.replan.pyvrp_engine import solve_pyvrp
from gcs.replan.build import build_problem, situation_from_scenario
from gcs.replan.exact import solve_exact
from gcs.replan.free_plan import solve_free
from gcs.replan.free_search import search_free
from bench.planner.op_instances import data_dir, instance_paths, load_bks, read_instance
from gcs.replan.problem import ReplanProblem
from missions.loader import load_scenario

OURS = "pyvrp+ls"
SOLVERS = (OURS, "pyvrp", "ortools")
EXTRA = ("ils",)  # our local search alone (free_search, from scratch): --solvers only
SEEDLESS = ("ortools",)
_OPT_TOL = 1e-6


def _run(solver: str, problem: ReplanProblem, limit_s: float, seed: int
         ) -> tuple[list[int] | None, list[dict[str, object]]]:
    if solver == OURS:
        res = solve_free(problem, seed=seed, deadline_s=limit_s)
        return res.route, [{"solver": s.solver, "reward": s.reward, "seconds": s.seconds}
                           for s in res.stages]
    if solver == "pyvrp":
        return solve_pyvrp(problem, limit_s, seed=seed, check=False), []
    if solver == "ortools":
        return solve_ortools(problem, limit_s, check=False), []
    if solver == "ils":
        found = search_free(problem, rng=np.random.default_rng(seed),
                            stop_at_s=time.perf_counter() + limit_s)
        return found.route, []
    raise ValueError(f"unknown solver {solver!r}: one of {', '.join(SOLVERS + EXTRA)}")


def _instances(pattern: str, scenarios: list[str]) -> list[tuple[str, str, ReplanProblem, float]]:
    """(set, name, problem, reference reward): classic instances, then the scenarios."""
    out = []
    paths = [p for p in instance_paths() if fnmatch.fnmatch(p.stem, pattern)]
    if paths:
        bks = load_bks()
        out += [("tsiligirides", p.stem, read_instance(p), bks[p.stem].reward) for p in paths]
    for name in scenarios:
        scenario = load_scenario(name)
        problem = build_problem(scenario, situation_from_scenario(scenario)).problem
        ref = solve_exact(problem, order="free", time_limit_s=120.0)
        if not ref.optimal:
            print(f"{name}: the exact reference did not prove its {ref.reward:g} optimal in 120 s",
                  file=sys.stderr)
        out.append(("scenario", name, problem, ref.reward))
    return out


def _summary(rows: list[dict[str, object]], limits: list[float], seeds: list[int],
             solvers: list[str], group: str) -> list[dict[str, object]]:
    out = []
    for limit in limits:
        for solver in solvers:
            per_seed = []
            for seed in ([None] if solver in SEEDLESS else seeds):
                mine = [r for r in rows if r["set"] == group and r["solver"] == solver
                        and r["time_limit_s"] == limit and r["seed"] == seed]
                if not mine:
                    continue
                gaps = [float(r["gap_pct"]) for r in mine]  # type: ignore[arg-type]
                per_seed.append({"seed": seed, "instances": len(mine),
                                 "mean_gap_pct": statistics.fmean(gaps),
                                 "optimal": sum(g <= _OPT_TOL for g in gaps),
                                 "infeasible": sum(r["status"] != "ok" for r in mine),
                                 "max_time_s": max(float(r["time_s"]) for r in mine)})  # type: ignore[arg-type]
            if per_seed:
                out.append({
                    "set": group, "solver": solver, "time_limit_s": limit,
                    "median_mean_gap_pct": statistics.median(s["mean_gap_pct"] for s in per_seed),  # type: ignore[misc]
                    "median_optimal": statistics.median(s["optimal"] for s in per_seed),  # type: ignore[misc]
                    "per_seed": per_seed,
                })
    return out


def _stage_effect(rows: list[dict[str, object]]) -> dict[str, object]:
    """How often each stage of ours raised the best reward (over all its runs)."""
    counts: dict[str, int] = {}
    runs = 0
    for r in rows:
        stages = r.get("stages")
        if r["solver"] != OURS or not isinstance(stages, list) or not stages:
            continue
        runs += 1
        before = 0.0
        for k, stage in enumerate(stages):
            label = f"{k + 1}:{stage['solver']}"
            if k and float(stage["reward"]) > before + _OPT_TOL:
                counts[label] = counts.get(label, 0) + 1
            before = float(stage["reward"])
    return {"runs": runs, "raised_by_stage": counts}


def _print(summary: list[dict[str, object]], title: str) -> None:
    print(f"\n{title}")
    print("| solver | limit s | mean gap (median of seeds) | optimal (median) | per seed: mean gap / "
          "optimal | infeasible | slowest run s |")
    print("|---|---|---|---|---|---|---|")
    for s in summary:
        per = s["per_seed"]
        assert isinstance(per, list)
        seeds = ", ".join(f"{p['mean_gap_pct']:.3f}% / {p['optimal']}" for p in per)
        n = per[0]["instances"]
        print(f"| {s['solver']} | {s['time_limit_s']:g} | {s['median_mean_gap_pct']:.3f}% | "
              f"{s['median_optimal']:g}/{n} | {seeds} | "
              f"{sum(p['infeasible'] for p in per)} | {max(p['max_time_s'] for p in per):.2f} |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time-limits", default="1,5", help="seconds, comma-separated")
    parser.add_argument("--seeds", default="0,1,2", help="comma-separated")
    parser.add_argument("--solvers", default=",".join(SOLVERS),
                        help=f"from {', '.join(SOLVERS + EXTRA)} (default: {', '.join(SOLVERS)})")
    parser.add_argument("--instances", default="*", help="glob on classic instance names "
                        "('' for none)")
    parser.add_argument("--scenarios", default="default,figure5,harder",
                        help="shipped scenarios, over all their nodes ('' for none)")
    parser.add_argument("--out", type=Path, default=Path("out/bench_free.json"))
    args = parser.parse_args(argv)
    try:
        limits = [float(x) for x in args.time_limits.split(",") if x]
        seeds = [int(x) for x in args.seeds.split(",") if x]
    except ValueError:
        parser.error("--time-limits and --seeds take comma-separated numbers")
    solvers = [s for s in args.solvers.split(",") if s]
    unknown = [s for s in solvers if s not in SOLVERS + EXTRA]
    if unknown:
        parser.error(f"unknown solver(s) {', '.join(unknown)}: one of "
                     f"{', '.join(SOLVERS + EXTRA)}")
    root = data_dir()
    if args.instances and (root is None or not root.is_dir()):
        where = "UAV_REPLAN_OP_DATA is not set" if root is None else f"no folder {root}"
        parser.error(f"the classic OP instances are not here ({where}): set UAV_REPLAN_OP_DATA "
                     "to their folder, or give --instances ''")
    instances = _instances(args.instances, [s for s in args.scenarios.split(",") if s])
    rows: list[dict[str, object]] = []
    load_before = os.getloadavg()
    cpu0, wall0 = time.process_time(), time.perf_counter()
    for limit in limits:
        for seed in seeds:
            for group, name, problem, ref in instances:
                for solver in solvers:
                    if solver in SEEDLESS and seed != seeds[0]:
                        continue
                    t0 = time.perf_counter()
                    route, stages = _run(solver, problem, limit, seed)
                    elapsed = time.perf_counter() - t0
                    ok = route is not None and not problem.check_route(route, ordered=False)
                    reward = problem.route_reward(route) if ok and route is not None else 0.0
                    rows.append({
                        "set": group, "instance": name, "solver": solver, "time_limit_s": limit,
                        "seed": None if solver in SEEDLESS else seed, "reward": reward,
                        "reference": ref, "status": "ok" if ok else (
                            "no_solution" if route is None else "infeasible"),
                        "gap_pct": 100.0 * (ref - reward) / ref if ref > 0 else 0.0,
                        "time_s": elapsed, **({"stages": stages} if stages else {}),
                    })
            print(f"limit {limit:g} s, seed {seed}: done", file=sys.stderr, flush=True)
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    load_after = os.getloadavg()
    groups = [g for g in ("tsiligirides", "scenario") if any(r["set"] == g for r in rows)]
    summary = {g: _summary(rows, limits, seeds, solvers, g) for g in groups}
    titles = {"tsiligirides": "Tsiligirides sets 1-3: gap to the best known solution",
              "scenario": "Scenarios over all nodes: gap to the exact optimum"}
    for g in groups:
        _print(summary[g], titles[g])
    for name in dict.fromkeys(str(r["instance"]) for r in rows if r["set"] == "scenario"):
        print(f"\n{name}: reward per limit, solver and seed")
        for limit in limits:
            cells = []
            for solver in solvers:
                got = [f"{r['reward']:g}" for r in rows if r["instance"] == name
                       and r["solver"] == solver and r["time_limit_s"] == limit]
                cells.append(f"{solver} {'/'.join(got)}")
            ref = next(r["reference"] for r in rows if r["instance"] == name)
            print(f"  {limit:g} s (optimum {ref:g}): " + "; ".join(cells))
    effect = _stage_effect(rows)
    print(f"\n{OURS} stages that raised the best route: {effect['raised_by_stage']} "
          f"(of {effect['runs']} runs; stage 1, PyVRP, always sets the first one)")
    print(f"load average before {load_before[0]:.2f}, after {load_after[0]:.2f}; this process got "
          f"{cpu / wall:.0%} of a core ({cpu:.0f} s CPU in {wall:.0f} s)")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({
        "time_limits_s": limits, "seeds": seeds, "solvers": solvers, "rows": rows,
        "summary": summary, "stage_effect": effect,
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                    "load_before": load_before, "load_after": load_after,
                    "cpu_s": cpu, "wall_s": wall},
    }, indent=1))
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
