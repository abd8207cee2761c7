"""Campaign benchmark: N paired draws (replan and rtl, optionally none) on K local workers.

    PYTHONPATH=. .venv/bin/python bench/bench_campaign.py --scenarios 1000 --workers 2 --out out/bench_campaign

Reports the wall time, flights per second and where each flight's time goes (physics,
estimation, planning: CPU seconds summed over flights; on a shared machine CPU / K is
what the wall time would be with K idle cores), then the campaign's summary tables.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from campaigns.engine import paired_tasks, run_tasks
from campaigns.results import flight_row, paired_rows, summary_rows, write_csv


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", type=int, default=1000)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--policy", nargs="+", default=["replan", "rtl"])
    p.add_argument("--out", type=Path, default=Path("out/bench_campaign"))
    args = p.parse_args(argv)
    tasks = paired_tasks(range(args.seed, args.seed + args.scenarios), args.policy)
    t0 = time.perf_counter()

    def progress(done: int, total: int) -> None:
        if done % 50 == 0 or done == total:
            print(f"{done}/{total} flights, {time.perf_counter() - t0:.0f} s", file=sys.stderr)

    results = run_tasks(tasks, workers=args.workers, progress=progress)
    wall = time.perf_counter() - t0
    split = {part: sum(getattr(r.timing, f"{part}_s") for r in results)
             for part in ("physics", "estimation", "planning")}
    by_policy = {pol: {part: sum(getattr(r.timing, f"{part}_s") for r in results
                                 if r.policy.value == pol) for part in split}
                 for pol in args.policy}
    report = {
        "scenarios": args.scenarios, "policies": args.policy, "workers": args.workers,
        "flights": len(results), "wall_s": round(wall, 1),
        "flights_per_s": round(len(results) / wall, 3),
        "cpu_s_total": round(sum(split.values()), 1),
        "idle_wall_s_estimate": round(sum(split.values()) / args.workers, 1),
        "cpu_s_by_part": {k: round(v, 1) for k, v in split.items()},
        "cpu_s_by_policy": {k: {p: round(v, 1) for p, v in d.items()}
                            for k, d in by_policy.items()},
        "summary": summary_rows(results),
        "paired": [row for a, b in (("replan", "rtl"), ("replan", "none"), ("rtl", "none"))
                   if a in args.policy and b in args.policy
                   for row in paired_rows(results, a, b)],
    }
    write_csv(args.out / "flights.csv", [flight_row(r) for r in results])
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench.json").write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
    print(json.dumps({k: v for k, v in report.items() if k not in ("summary", "paired")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
