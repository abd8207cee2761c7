"""Input fuzzing of the tools: how every mutated, oversized or special input ends.

Run: .venv/bin/python bench/bench_inputs.py [--per-field all|N] [--seed 1] [--subprocess 20]
     [--out out/]

Inputs (tests/missions/fuzz/mutate.py): every hostile value at every field of the default
scenario, the urban environment, the sample .plan, its .geojson, the sample YAML mission and an
agent config; the committed corpus (tests/missions/fuzz/corpus); and special files (17 MiB
sparse files, FIFOs, a directory, /dev/zero). Each runs through the tools that read it, in
process (tests/missions/fuzz/harness.py): missions validate and convert (mission files), missions
validate, gcs plan and onboard run --check --scenario (scenarios), onboard run --check --config
(agent configs). The corpus, plus ``--subprocess`` mutations drawn with the seed, also run as
real processes. A run is a clean refusal (the documented refusal code with a message), accepted,
a crash (an exception out of main, a traceback, another exit code, a refusal without a message)
or a hang (over 10 s). Prints a table and writes out/bench_inputs.json.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import argparse  # noqa: E402
import collections  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import random  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.missions.fuzz.harness import (  # noqa: E402
    TIMEOUT_S, Run, run_inprocess, run_subprocess, tools_for,
)
from tests.missions.fuzz.mutate import FuzzInput, corpus, generate, special_inputs  # noqa: E402

VERDICTS = ("refused", "accepted", "crash", "hang")


def _group(item: FuzzInput) -> str:
    return item.name.split(":", 1)[0]


def _run_all(items: list[FuzzInput], work: Path, via: str) -> list[Run]:
    runs = []
    runner = run_inprocess if via == "inprocess" else run_subprocess
    for k, item in enumerate(items):
        for j, tool in enumerate(tools_for(item.kind)):
            runs.append(runner(tool, item, work / f"{via}-{k}-{j}"))
        if (k + 1) % 250 == 0:
            print(f"  {via}: {k + 1}/{len(items)} inputs", flush=True)
    return runs


def _table(rows: list[tuple[str, int, list[Run]]]) -> list[str]:
    out = ["| inputs from | via | inputs | runs | clean refusals | accepted | crashes | hangs | "
           "slowest run s |", "|---|---|---|---|---|---|---|---|---|"]
    for label, n_inputs, runs in rows:
        c = collections.Counter(r.verdict for r in runs)
        slowest = max((r.seconds for r in runs), default=0.0)
        via = runs[0].via if runs else "-"
        out.append(f"| {label} | {via} | {n_inputs} | {len(runs)} | {c['refused']} | "
                   f"{c['accepted']} | {c['crash']} | {c['hang']} | {slowest:.2f} |")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-field", default="all",
                    help="hostile values drawn per field: all, or a number")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--subprocess", type=int, default=20, metavar="N",
                    help="mutations also run as real processes (the corpus always is)")
    ap.add_argument("--out", type=Path, default=Path("out"))
    args = ap.parse_args(argv)
    per_field = None if args.per_field == "all" else int(args.per_field)
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="bench_inputs.") as tmp:
        work = Path(tmp)
        mutations = list(generate(seed=args.seed, per_field=per_field))
        fixed = corpus() + special_inputs(work / "special")
        print(f"{len(mutations)} mutations, {len(fixed)} corpus and special inputs", flush=True)
        inproc = _run_all(mutations + fixed, work, "inprocess")
        sample = random.Random(args.seed).sample(mutations, min(args.subprocess, len(mutations)))
        subproc = _run_all(corpus() + sample, work, "subprocess")
    by_group: dict[str, list[FuzzInput]] = collections.defaultdict(list)
    for item in mutations + fixed:
        by_group[_group(item)].append(item)
    rows = []
    for group, items in by_group.items():
        names = {i.name for i in items}
        label = group if group in ("corpus", "special") else f"{group} mutations"
        rows.append((label, len(items), [r for r in inproc if r.input in names]))
    rows.append(("all", len(mutations) + len(fixed), inproc))
    rows.append(("corpus + sampled mutations", len(corpus()) + len(sample), subproc))
    by_tool = []
    for tool in sorted({r.tool for r in inproc}):
        mine = [r for r in inproc if r.tool == tool]
        by_tool.append((f"tool: {tool}", len({r.input for r in mine}), mine))
    lines = _table(rows) + [""] + _table(by_tool)
    print("\n".join(lines))
    bad = [r for r in inproc + subproc if r.verdict in ("crash", "hang")]
    for r in bad[:20]:
        print(f"\n{r.verdict}: {r.input} | {r.tool} ({r.via})\n    {r.detail[-400:]}")
    total_s = time.monotonic() - started
    args.out.mkdir(parents=True, exist_ok=True)
    out = args.out / "bench_inputs.json"
    counts = {label: {"inputs": n, "runs": len(runs),
                      **{v: sum(r.verdict == v for r in runs) for v in VERDICTS}}
              for label, n, runs in rows + by_tool}
    out.write_text(json.dumps({
        "seed": args.seed, "per_field": args.per_field, "subprocess": args.subprocess,
        "timeout_s": TIMEOUT_S, "total_s": round(total_s, 1),
        "python": platform.python_version(), "machine": platform.machine(),
        "cpus": os.cpu_count(), "counts": counts,
        "failures": [r.to_json() for r in bad],
        "slowest": [r.to_json() for r in sorted(inproc + subproc, key=lambda r: -r.seconds)[:10]],
    }, indent=1))
    print(f"\nwrote {out} ({total_s:.0f} s)")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
