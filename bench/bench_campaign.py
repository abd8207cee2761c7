"""Campaign benchmark: N paired draws (replan and rtl, optionally none) on K local workers.

    PYTHONPATH=. .venv/bin/python bench/bench_campaign.py --scenarios 100 --workers 2 --out out/bench_campaign

Reports the wall time, flights per second, the extrapolation to ``--target`` paired draws, and
where the time goes (physics, estimation, planning, other = setup, bookkeeping and outcome: CPU
seconds summed over flights; on a shared machine CPU / K is what the wall time would be with K
idle cores), then the campaign's summary tables. Everything also goes to ``bench.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from campaigns.cosim import FlightResult  # noqa: E402
from campaigns.engine import paired_tasks, run_tasks  # noqa: E402
from campaigns.results import (  # noqa: E402
    failure_rows, fault_table, flight_row, paired_rows, summary_rows, write_csv,
)

PARTS = ("physics", "estimation", "planning", "other")


def cpu_split(results: list[FlightResult]) -> dict[str, float]:
    return {part: sum(getattr(r.timing, f"{part}_s") for r in results) for part in PARTS}


def split_table(by_policy: dict[str, dict[str, float]], flights: dict[str, int]) -> str:
    """Markdown: CPU seconds per part and policy, per flight, and each part's share."""
    total = {part: sum(d[part] for d in by_policy.values()) for part in PARTS}
    grand = sum(total.values()) or 1.0
    lines = ["| policy | flights | " + " | ".join(f"{p} s" for p in PARTS) + " | CPU s/flight |",
             "|---" * (len(PARTS) + 3) + "|"]
    for pol, d in by_policy.items():
        n = max(flights[pol], 1)
        lines.append(f"| {pol} | {flights[pol]} | " + " | ".join(f"{d[p]:.1f}" for p in PARTS)
                     + f" | {sum(d.values()) / n:.2f} |")
    lines.append(f"| all | {sum(flights.values())} | "
                 + " | ".join(f"{total[p]:.1f} ({100 * total[p] / grand:.0f}%)" for p in PARTS)
                 + f" | {grand / max(sum(flights.values()), 1):.2f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", type=int, default=100)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--policy", nargs="+", default=["replan", "rtl"])
    p.add_argument("--target", type=int, default=1000, help="paired draws to extrapolate to")
    p.add_argument("--out", type=Path, default=Path("out/bench_campaign"))
    args = p.parse_args(argv)
    tasks = paired_tasks(range(args.seed, args.seed + args.scenarios), args.policy)
    t0 = time.perf_counter()

    def progress(done: int, total: int) -> None:
        if done % 50 == 0 or done == total:
            print(f"{done}/{total} flights, {time.perf_counter() - t0:.0f} s", file=sys.stderr)

    results = run_tasks(tasks, workers=args.workers, progress=progress)
    wall = time.perf_counter() - t0
    split = cpu_split(results)
    by_policy = {pol: cpu_split([r for r in results if r.policy.value == pol])
                 for pol in args.policy}
    flights = {pol: sum(r.policy.value == pol for r in results) for pol in args.policy}
    cpu = sum(split.values())
    scale = args.target / args.scenarios
    summary = summary_rows(results)
    pairs = [row for a, b in (("replan", "rtl"), ("replan", "none"), ("rtl", "none"))
             if a in args.policy and b in args.policy for row in paired_rows(results, a, b)]
    failures = failure_rows(results)
    report: dict[str, object] = {
        "scenarios": args.scenarios, "policies": args.policy, "workers": args.workers,
        "flights": len(results), "wall_s": round(wall, 1),
        "flights_per_s": round(len(results) / wall, 3),
        "cpu_s_total": round(cpu, 1),
        "cpu_s_per_draw": round(cpu / args.scenarios, 3),
        "idle_wall_s_estimate": round(cpu / args.workers, 1),
        "target_scenarios": args.target,
        "target_wall_min_measured": round(wall * scale / 60.0, 1),
        "target_wall_min_idle_cores": round(cpu * scale / args.workers / 60.0, 1),
        "cpu_s_by_part": {k: round(v, 1) for k, v in split.items()},
        "cpu_share_by_part": {k: round(v / cpu, 3) if cpu else 0.0 for k, v in split.items()},
        "cpu_s_by_policy": {k: {p: round(v, 1) for p, v in d.items()}
                            for k, d in by_policy.items()},
        "failures": failures, "summary": summary, "paired": pairs,
    }
    write_csv(args.out / "flights.csv", [flight_row(r) for r in results])
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench.json").write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
    print(split_table(by_policy, flights))
    print()
    print(fault_table(summary, pairs))
    print(f"\n{len(results)} flights in {wall:.1f} s wall ({report['flights_per_s']} flights/s); "
          f"{args.target} paired draws: {report['target_wall_min_measured']} min at this load, "
          f"{report['target_wall_min_idle_cores']} min on {args.workers} idle cores "
          f"(CPU {cpu:.1f} s / {args.workers})")
    print(json.dumps({k: v for k, v in report.items()
                      if k not in ("summary", "paired", "failures")}))
    for row in failures:
        print(json.dumps(row))
    return 0


if __name__ == "__main__":
    sys.exit(main())
