"""Onboard benchmark, the script form of ``onboard bench`` (the driver is bench.onboard.flights).

    .venv/bin/python bench/bench_onboard.py                       # summary JSON on stdout
    .venv/bin/python bench/bench_onboard.py --json out/bench_onboard.json --seeds 6
    .venv/bin/python bench/bench_onboard.py fit-cell              # re-derive the agent's cell model
    .venv/bin/python bench/bench_onboard.py cycle                 # the estimator cycle, old and new

``cycle`` flies the benchmark's flights (the same as ``onboard bench``: ``--seeds`` per fault
type, ``--fault-free``) twice each, once with the estimators' reference implementation
(tests/onboard/estimators/_reference_rul.py: one draw at a time through a scalar bisection)
and once with the shipped ones, alternating which goes first, so both see the same machine
load. Each flight must come out the same both ways (detections, policy triggers, the scored
prediction). Prints a table of the 10 s assessment's CPU time (median, p95), its wall time and
the per-sample update's CPU time, and writes JSON (default out/bench_onboard_cycle.json).

The names tests and notebooks used from here (``fly``, ``FlightSpec``, ...) are re-exported.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.onboard.flights import (  # noqa: E402,F401 (re-exported)
    EOD_AFTER_S, PERIOD_S, CellFit, FlightRecord, FlightSpec, InjectedFault, bench_flights,
    characterise_cell, fit_cell, fly, main, outcome, run_bench,
)
from missions.exit_codes import ExitCode  # noqa: E402
from tests.onboard.estimators._reference_rul import reference_estimators  # noqa: E402

VARIANTS = ("reference", "shipped")


def _fly(variant: str, spec: FlightSpec, to_cutoff: bool) -> FlightRecord:
    if variant == "reference":
        with reference_estimators():
            return fly(spec, to_cutoff=to_cutoff)
    return fly(spec, to_cutoff=to_cutoff)


def _same_flight(a: FlightRecord, b: FlightRecord) -> bool:
    return (a.detections == b.detections and a.triggers == b.triggers
            and a.prediction == b.prediction and len(a.assess_s) == len(b.assess_s)
            and (a.true_eod_s == b.true_eod_s
                 or (math.isnan(a.true_eod_s) and math.isnan(b.true_eod_s))))


def _ms(values: list[float]) -> dict[str, float]:
    return {"median_ms": 1000.0 * statistics.median(values),
            "p95_ms": 1000.0 * float(np.percentile(values, 95)), "n": len(values)}


def cycle(*, seeds: int, fault_free: int, out: str | None) -> dict[str, object]:
    """Fly every benchmark flight with both estimator variants; the timing summary."""
    flights = bench_flights(seeds=seeds, fault_free=fault_free)
    fly(flights[0][0], agent_until_s=60.0)  # imports, first calls
    load_before = os.getloadavg()
    assess: dict[str, list[float]] = {v: [] for v in VARIANTS}
    wall: dict[str, list[float]] = {v: [] for v in VARIANTS}
    update: dict[str, list[float]] = {v: [] for v in VARIANTS}
    ratios: list[float] = []
    same = 0
    t0 = time.perf_counter()
    for k, (spec, to_cutoff) in enumerate(flights):
        order = VARIANTS if k % 2 == 0 else VARIANTS[::-1]
        records = {v: _fly(v, spec, to_cutoff) for v in order}
        for v, r in records.items():
            assess[v] += r.assess_s
            wall[v] += r.assess_wall_s
            update[v] += r.cycle_s
        ref, new = records["reference"], records["shipped"]
        if _same_flight(ref, new):
            same += 1
            ratios += [b / a for a, b in zip(ref.assess_s, new.assess_s, strict=True) if a > 0]
        print(f"flight {k + 1}/{len(flights)}: {len(new.assess_s)} assessments, reference "
              f"{1000 * statistics.median(ref.assess_s):.2f} ms, shipped "
              f"{1000 * statistics.median(new.assess_s):.2f} ms CPU median",
              file=sys.stderr)
    summary: dict[str, object] = {
        "command": "bench/bench_onboard.py cycle " + " ".join(sys.argv[2:]),
        "flights": len(flights), "flights_identical": same,
        "elapsed_s": time.perf_counter() - t0,
        "load_1min_before_after": [load_before[0], os.getloadavg()[0]],
        "cpus": os.cpu_count(), "python": platform.python_version(),
        "numpy": np.__version__,
        "variants": {v: {"assessment_cpu": _ms(assess[v]), "assessment_wall": _ms(wall[v]),
                         "update_cpu": _ms(update[v])} for v in VARIANTS},
        "assessment_cpu_ratio_median": statistics.median(ratios) if ratios else None,
    }
    _table(summary)
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {out}")
    return summary


def _table(summary: dict[str, object]) -> None:
    variants = summary["variants"]
    assert isinstance(variants, dict)
    print("| estimators | assessments | assessment CPU median | p95 | wall median "
          "| per-sample update CPU median | p95 |")
    print("|---|---|---|---|---|---|---|")
    for v in VARIANTS:
        a, w, u = (variants[v][key] for key in ("assessment_cpu", "assessment_wall",
                                                 "update_cpu"))
        print(f"| {v} | {a['n']} | {a['median_ms']:.2f} ms | {a['p95_ms']:.2f} ms "
              f"| {w['median_ms']:.2f} ms | {u['median_ms']:.3f} ms | {u['p95_ms']:.3f} ms |")
    ratio = summary["assessment_cpu_ratio_median"]
    load = summary["load_1min_before_after"]
    assert isinstance(load, list)
    print(f"\n{summary['flights_identical']}/{summary['flights']} flights identical both ways; "
          f"shipped/reference per assessment: median {ratio:.3f}; load "
          f"{load[0]:.1f} -> {load[1]:.1f} on {summary['cpus']} CPUs")


def cycle_main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="bench_onboard.py cycle",
                                 description="the estimator cycle, reference and shipped")
    ap.add_argument("--seeds", type=int, default=4, metavar="N", help="flights per fault type")
    ap.add_argument("--fault-free", type=int, default=20, metavar="N")
    ap.add_argument("--out", default="out/bench_onboard_cycle.json")
    args = ap.parse_args(argv)
    if args.seeds < 1 or args.fault_free < 0:
        print(f"bench_onboard.py cycle: --seeds must be >= 1 and --fault-free >= 0, got "
              f"{args.seeds} and {args.fault_free}", file=sys.stderr)
        return ExitCode.BAD_INPUT
    summary = cycle(seeds=args.seeds, fault_free=args.fault_free, out=args.out)
    return 0 if summary["flights_identical"] == summary["flights"] else 1


if __name__ == "__main__":
    if sys.argv[1:2] == ["cycle"]:
        sys.exit(cycle_main(sys.argv[2:]))
    sys.exit(main())
