"""build_problem benchmark: the per-request build of the replanning problem, old (uncached,
per-pair path loop: tests/missions/_reference_graph.py) beside new (the environment's static
visibility tests cached per process, all pairs' paths reconstructed at once), interleaved in one
run so both see the same machine load.

    .venv/bin/python bench/bench_build.py
    .venv/bin/python bench/bench_build.py --scenario harder --requests 30 --cold-rounds 7 --pin 0
    .venv/bin/python bench/bench_build.py --next-index 1   # 54 nodes: 2,862 pairs

Requests: hover points spread over the area, each with its own progress (exclusion set; or
all at ``--next-index``), the same list for both builds. Cold: the first request after an
empty cache (the new build fills it; the old one has none), median over ``--cold-rounds``.
Warm: every request after that. Each new problem is checked against the old one (largest
absolute difference of its matrices). Prints a table and writes JSON (default
out/bench_build.json).
"""

from __future__ import annotations

import os

# Before numpy loads: one BLAS thread, so the figure stands for one core.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs.replan.build import (  # noqa: E402
    BuiltProblem, Situation, build_problem, situation_from_scenario,
)
from missions.graph import clear_static_cache  # noqa: E402
from missions.loader import load_scenario  # noqa: E402
from missions.scenario import Scenario  # noqa: E402
from tests.missions._reference_graph import free_points, reference_paths  # noqa: E402


def _requests(scenario: Scenario, count: int, seed: int, next_index: int | None
              ) -> list[Situation]:
    base = situation_from_scenario(scenario)
    n_wps = len(scenario.waypoint_ids)
    rng = np.random.default_rng(seed)
    hovers = free_points(scenario.environment, count, seed=seed)
    return [dataclasses.replace(base, position_enu_m=h, next_index=int(
        rng.integers(1, n_wps) if next_index is None else next_index)) for h in hovers]


def _old(scenario: Scenario, situation: Situation) -> BuiltProblem:
    with reference_paths():
        return build_problem(scenario, situation)


def _new(scenario: Scenario, situation: Situation) -> BuiltProblem:
    return build_problem(scenario, situation)


def _timed(build: Callable[[Scenario, Situation], BuiltProblem], scenario: Scenario,
           situation: Situation) -> tuple[float, BuiltProblem]:
    t0 = time.perf_counter()
    built = build(scenario, situation)
    return time.perf_counter() - t0, built


def _max_diff(a: BuiltProblem, b: BuiltProblem) -> float:
    p, q = a.problem, b.problem
    if p.node_ids != q.node_ids:
        return float("inf")
    return max(float(np.abs(getattr(p, f) - getattr(q, f)).max())
               for f in ("distance_m", "time_s", "energy_wh", "order"))


def _stats(xs: list[float]) -> dict[str, float]:
    return {"median_s": statistics.median(xs), "min_s": min(xs), "max_s": max(xs),
            "p90_s": float(np.percentile(xs, 90)), "n": len(xs)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default="default")
    ap.add_argument("--requests", type=int, default=30)
    ap.add_argument("--cold-rounds", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--next-index", type=int, default=None,
                    help="every request's progress (default: random per request)")
    ap.add_argument("--pin", type=int, default=None, help="pin to this CPU (Linux)")
    ap.add_argument("--out", default="out/bench_build.json")
    args = ap.parse_args()
    if args.pin is not None and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {args.pin})
    scenario = load_scenario(args.scenario)
    requests = _requests(scenario, args.requests, args.seed, args.next_index)
    # One throwaway build of each so imports and first-call costs are not in any figure.
    _old(scenario, requests[0])
    _new(scenario, requests[0])

    cold: dict[str, list[float]] = {"old": [], "new": []}
    for _ in range(args.cold_rounds):
        clear_static_cache()
        cold["new"].append(_timed(_new, scenario, requests[0])[0])
        cold["old"].append(_timed(_old, scenario, requests[0])[0])
    clear_static_cache()
    _new(scenario, requests[0])
    warm: dict[str, list[float]] = {"old": [], "new": []}
    worst = 0.0
    for k, situation in enumerate(requests):
        order = (("new", _new), ("old", _old)) if k % 2 else (("old", _old), ("new", _new))
        built: dict[str, BuiltProblem] = {}
        for name, build in order:
            dt, built[name] = _timed(build, scenario, situation)
            warm[name].append(dt)
        worst = max(worst, _max_diff(built["new"], built["old"]))

    rows = []
    for phase, data in (("cold", cold), ("warm", warm)):
        old_s, new_s = _stats(data["old"]), _stats(data["new"])
        rows.append({"phase": phase, "old": old_s, "new": new_s,
                     "ratio": old_s["median_s"] / new_s["median_s"]})
    progress = "random" if args.next_index is None else args.next_index
    print(f"build_problem, scenario {args.scenario}, next_index {progress}: "
          f"{args.requests} requests, "
          f"{args.cold_rounds} cold rounds; max |new - old| over the matrices = {worst:.3g}")
    print(f"{'phase':<6}{'n':>4}{'old median ms':>15}{'new median ms':>15}"
          f"{'new p90 ms':>12}{'old/new':>9}")
    for r in rows:
        print(f"{r['phase']:<6}{r['new']['n']:>4}{1e3 * r['old']['median_s']:>15.2f}"
              f"{1e3 * r['new']['median_s']:>15.2f}{1e3 * r['new']['p90_s']:>12.2f}"
              f"{r['ratio']:>8.1f}x")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({
        "scenario": args.scenario, "requests": args.requests, "cold_rounds": args.cold_rounds,
        "seed": args.seed, "next_index": args.next_index, "pin": args.pin,
        "python": platform.python_version(),
        "machine": platform.machine(), "load_avg": os.getloadavg(),
        "max_abs_diff": worst, "rows": rows,
        "raw_s": {"cold": cold, "warm": warm},
    }, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
