"""Exact solver benchmark: time to the proven optimum on the shipped scenarios, in free order over
all nodes and over the 25 m cutoff set, and in trajectory order over the cutoff set (the GA's
search space).

    .venv/bin/python bench/bench_exact.py
    .venv/bin/python bench/bench_exact.py --repeats 5 --scenarios harder

Each repeat solves every problem once, in turn (so they all see the same load), with a 120 s
limit. Reports the median wall and CPU time, the reward, whether it was proven optimal, and the
MILP rounds (0: the root LP bound proved the incumbent optimal). Prints a table and writes JSON
(default out/bench_exact.json).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs.replan.build import build_problem, situation_from_scenario
from gcs.replan.exact import solve_exact
from missions.loader import load_scenario

LIMIT_S = 120.0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", default="default,figure5,harder")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path("out/bench_exact.json"))
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats must be >= 1, got {args.repeats}")
    problems = []
    for name in (s for s in args.scenarios.split(",") if s):
        scenario = load_scenario(name)
        full = build_problem(scenario, situation_from_scenario(scenario)).problem
        cut = full.within_cutoff(scenario.replanning.cutoff_m)
        problems.append((name, "free, all nodes", "free", full))
        problems.append((name, f"free, {scenario.replanning.cutoff_m:g} m cutoff", "free", cut))
        problems.append((name, f"ordered, {scenario.replanning.cutoff_m:g} m cutoff", "ordered",
                         cut))
    runs: dict[tuple[str, str], list[dict[str, object]]] = {}
    load_before = os.getloadavg()
    for _ in range(args.repeats):
        for name, label, order, problem in problems:
            cpu0 = time.process_time()
            res = solve_exact(problem, order=order, time_limit_s=LIMIT_S)  # type: ignore[arg-type]
            runs.setdefault((name, label), []).append({
                "wall_s": res.runtime_s, "cpu_s": time.process_time() - cpu0,
                "reward": res.reward, "optimal": res.optimal, "rounds": res.rounds})
    load_after = os.getloadavg()
    print("| scenario | problem | candidates | median s | median CPU s | reward | proven | "
          "MILP rounds |")
    print("|---|---|---|---|---|---|---|---|")
    table = []
    for (name, label), rs in runs.items():
        n = len(next(p for p in problems if p[0] == name and p[1] == label)[3].candidates)
        row = {"scenario": name, "problem": label, "candidates": n,
               "median_wall_s": statistics.median(float(r["wall_s"]) for r in rs),  # type: ignore[arg-type]
               "median_cpu_s": statistics.median(float(r["cpu_s"]) for r in rs),  # type: ignore[arg-type]
               "rewards": sorted({float(r["reward"]) for r in rs}),  # type: ignore[arg-type]
               "all_optimal": all(bool(r["optimal"]) for r in rs),
               "rounds": [r["rounds"] for r in rs], "runs": rs}
        table.append(row)
        print(f"| {name} | {label} | {n} | {row['median_wall_s']:.2f} | "
              f"{row['median_cpu_s']:.2f} | {'/'.join(f'{x:g}' for x in row['rewards'])} | "
              f"{'yes' if row['all_optimal'] else 'no'} | "
              f"{', '.join(str(x) for x in row['rounds'])} |")
    print(f"load average before {load_before[0]:.2f}, after {load_after[0]:.2f} "
          f"({os.cpu_count()} CPUs)")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"limit_s": LIMIT_S, "repeats": args.repeats, "table": table,
                                    "load_before": load_before, "load_after": load_after},
                                   indent=1))
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
