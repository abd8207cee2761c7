"""Start-up benchmark: whole commands in fresh processes, as a user runs them.

    .venv/bin/python bench/bench_startup.py
    .venv/bin/python bench/bench_startup.py --runs 9 --out out/bench_startup.json

Each command runs once untimed (it writes Python's bytecode cache), then ``--runs`` times, the
commands interleaved round by round so all see the same machine load. Wall time is the whole
process, start-up included. ``gcs plan`` also reports its planner's own runtime and reward (its
``--json``). Nothing else is cached: every ``gcs plan`` builds the visibility graph, the problem
and the plan anew. Prints a table (medians) and writes JSON (default out/bench_startup.json).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

BIN = Path(sys.executable).parent
HELP_COMMANDS: tuple[tuple[str, ...], ...] = (
    ("gcs", "--help"), ("gcs", "serve", "--help"), ("gcs", "plan", "--help"),
    ("onboard", "--help"), ("onboard", "run", "--help"), ("missions", "--help"),
    ("mavlink-sim", "--help"),
)
PLAN = ("gcs", "plan", "--scenario", "default", "--json")
PLAN_TABLE = ("gcs", "plan", "--scenario", "default")  # the plan as rich's table


def _run(argv: tuple[str, ...]) -> tuple[float, str]:
    t0 = time.perf_counter()
    done = subprocess.run([str(BIN / argv[0]), *argv[1:]], capture_output=True, text=True,
                          check=False, env={**os.environ, "COLUMNS": "100"})
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"bench_startup.py: error: {' '.join(argv)} exited "
                         f"{done.returncode}: {done.stderr.strip()[-300:]}")
    return wall, done.stdout


def measure(runs: int) -> dict[str, object]:
    commands = (*HELP_COMMANDS, PLAN, PLAN_TABLE)
    for argv in commands:
        _run(argv)
    walls: dict[str, list[float]] = {" ".join(a): [] for a in commands}
    plan_runtimes: list[float] = []
    rewards: set[float] = set()
    for _ in range(runs):
        for argv in commands:
            wall, out = _run(argv)
            walls[" ".join(argv)].append(wall)
            if argv == PLAN:
                doc = json.loads(out)
                plan_runtimes.append(float(doc["runtime_s"]))
                rewards.add(float(doc["reward"]))
    return {
        "runs": runs, "python": platform.python_version(), "load_avg": os.getloadavg(),
        "wall_s": {k: {"median": statistics.median(v), "min": min(v), "max": max(v),
                       "all": v} for k, v in walls.items()},
        "plan_runtime_s_median": statistics.median(plan_runtimes),
        "plan_rewards": sorted(rewards),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="bench_startup.py", description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=7, metavar="N", help="timed runs per command")
    ap.add_argument("--out", type=Path, default=Path("out/bench_startup.json"),
                    help="the JSON record")
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error(f"--runs must be at least 1, got {args.runs}")
    doc = measure(args.runs)
    print(f"| command | wall median | min | max |  (load {doc['load_avg'][0]:.1f}, "
          f"{args.runs} runs)")
    print("|---|---|---|---|")
    for name, w in doc["wall_s"].items():  # type: ignore[union-attr]
        print(f"| `{name}` | {w['median']:.3f} s | {w['min']:.3f} s | {w['max']:.3f} s |")
    print(f"gcs plan: planner runtime median {doc['plan_runtime_s_median']:.3f} s, "
          f"reward {doc['plan_rewards']}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
