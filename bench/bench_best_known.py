"""The best known plan of each scale scenario over all its candidates (no cutoff), in the
mission's order: the exact solver with a long limit, and long heuristic runs (beam+ga over every
candidate, no early stop, ``--seeds`` seeds x ``--limit`` s each, as many generations as fit).

    .venv/bin/python bench/bench_best_known.py                          # district and city
    .venv/bin/python bench/bench_best_known.py --scenarios city --seeds 10 --limit 60 --workers 2

Every plan is re-checked from scratch against the limits. The shipped planner's reward (from
`bench/bench_scale.py`) is compared against the best of all of these. Prints a table and writes
JSON (default out/bench_best_known.json).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import json
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs.planning import PlanOutcome, plan
from gcs.procs import pool_kwargs
from gcs.replan.build import build_problem, situation_from_scenario
from gcs.replan.ga import GAParams
from missions.loader import load_scenario

LONG_MODS = "BC"  # every candidate (no A), seeded originals and adaptive rates, no early stop (D)
LONG_GENERATIONS = 10**7  # the limit ends the run, not a generation count


def _checked(name: str, result: PlanOutcome) -> float:
    """The plan's reward, re-checked against the limits from scratch (0 if it fails)."""
    scenario = load_scenario(name)
    problem = build_problem(scenario, situation_from_scenario(scenario)).problem
    index = {nid: i for i, nid in enumerate(problem.node_ids)}
    route = [index[w] for w in result.waypoints]
    if not result.feasible or problem.check_route(route, ordered=True):
        return 0.0
    return float(problem.route_reward(route))


def long_run(name: str, seed: int, limit_s: float) -> dict[str, object]:
    scenario = load_scenario(name)
    problem = build_problem(scenario, situation_from_scenario(scenario)).problem
    result = plan(problem, solver="beam+ga", mods=LONG_MODS, seed=seed, deadline_s=limit_s,
                  params=GAParams(generations=LONG_GENERATIONS))
    return {"seed": seed, "reward": _checked(name, result), "runtime_s": result.runtime_s,
            "generations": result.generations}


def exact_run(name: str, limit_s: float) -> dict[str, object]:
    scenario = load_scenario(name)
    problem = build_problem(scenario, situation_from_scenario(scenario)).problem
    t0 = time.perf_counter()
    result = plan(problem, solver="exact", mods="vanilla", deadline_s=limit_s)
    return {"reward": _checked(name, result) if result.feasible else None,
            "optimal": bool(result.optimal), "bound": result.bound,
            "wall_s": time.perf_counter() - t0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", default=["district", "city"])
    ap.add_argument("--seeds", type=int, default=10, help="long heuristic runs per scenario")
    ap.add_argument("--limit", type=float, default=60.0, metavar="S", help="each run's limit")
    ap.add_argument("--exact-limit", type=float, default=600.0, metavar="S")
    ap.add_argument("--workers", type=int, default=2, help="runs side by side (one core each)")
    ap.add_argument("--out", type=Path, default=Path("out/bench_best_known.json"))
    args = ap.parse_args()
    rows = []
    with ProcessPoolExecutor(max_workers=args.workers, **pool_kwargs()) as pool:
        for name in args.scenarios:
            exact = pool.submit(exact_run, name, args.exact_limit)
            runs = [pool.submit(long_run, name, seed, args.limit) for seed in range(args.seeds)]
            long = [f.result() for f in runs]
            ex = exact.result()
            rewards = [float(r["reward"]) for r in long]  # type: ignore[arg-type]
            best = max([*rewards, float(ex["reward"] or 0.0)])  # type: ignore[arg-type]
            rows.append({"scenario": name, "exact": ex, "long_runs": long,
                         "long_best": max(rewards), "long_min": min(rewards), "best_known": best})
            print(f"{name}: done", file=sys.stderr, flush=True)
    print("| scenario | exact, all candidates | long runs (reward min-max) | best known |")
    print("|---|---|---|---|")
    for r in rows:
        ex = r["exact"]
        proof = "optimal" if ex["optimal"] else f"not proved, bound {ex['bound']}"  # type: ignore[index]
        print(f"| `{r['scenario']}` | {ex['reward']} ({proof}, {ex['wall_s']:.0f} s) | "  # type: ignore[index]
              f"{r['long_min']:.0f}-{r['long_best']:.0f} ({args.seeds} x {args.limit:g} s) | "
              f"{r['best_known']:.0f} |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"python": platform.python_version(), "seeds": args.seeds,
                                    "limit_s": args.limit, "exact_limit_s": args.exact_limit,
                                    "mods": LONG_MODS, "rows": rows}, indent=1))
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
