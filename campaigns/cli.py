"""`gcs campaign`: Monte Carlo flights under each policy, and `gcs campaign risk`.

    gcs campaign --scenarios 200 --policy replan rtl none --workers 2 --out out/campaign
    gcs campaign --scenarios 200 --cluster tcp://10.0.0.5:8786 --out out/campaign
    gcs campaign risk --scenarios 300 --margins 0.16 0.20 0.24 0.30 --workers 2 --out out/risk

Draw seeds are ``--seed``, ``--seed + 1``, ...; the same seed is the same flight anywhere.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import TYPE_CHECKING

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

from campaigns.cosim import CosimSettings
from campaigns.planner import PlannerSettings
from campaigns.policies import CampaignPolicy

if TYPE_CHECKING:
    from campaigns.engine import Task


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("campaign", help="Monte Carlo fault campaigns (none / rtl / replan)")
    p.add_argument("study", nargs="?", choices=("run", "risk"), default="run",
                   help="run: flights per policy (default); risk: safe return against margin")
    p.add_argument("--scenarios", type=int, required=True, metavar="N", help="draws to fly")
    p.add_argument("--policy", nargs="+", default=["replan", "rtl", "none"],
                   choices=[c.value for c in CampaignPolicy])
    p.add_argument("--planner", choices=("ga", "ga+ls", "exact"), default="ga")
    p.add_argument("--generations", type=int, default=100, help="the GA's generation cap")
    p.add_argument("--margin", type=float, default=None, help="GCS margin (default: scenario's)")
    p.add_argument("--margins", type=float, nargs="+", default=None, help="risk: margins to try")
    p.add_argument("--workers", type=int, default=None, metavar="K")
    p.add_argument("--cluster", default=None, metavar="ADDRESS",
                   help="Dask scheduler address (tcp://host:8786), or 'local' for a LocalCluster")
    p.add_argument("--seed", type=int, default=0, help="first draw seed")
    p.add_argument("--out", type=Path, default=Path("out/campaign"))
    p.set_defaults(handler=_handle)


def _handle(args: argparse.Namespace) -> int:
    from gcs.cli import ArgumentError

    if args.scenarios < 1:
        raise ArgumentError(f"--scenarios must be >= 1, got {args.scenarios}")
    if args.workers is not None and args.workers < 1:
        raise ArgumentError(f"--workers must be >= 1, got {args.workers}")
    try:
        planner = PlannerSettings(solver=args.planner, max_generations=args.generations,
                                  gcs_margin_frac=args.margin)
    except ValueError as exc:
        raise ArgumentError(str(exc)) from exc
    settings = dataclasses.replace(CosimSettings(), planner=planner)
    seeds = range(args.seed, args.seed + args.scenarios)
    with Progress("[progress.description]{task.description}", BarColumn(),
                  MofNCompleteColumn(), TimeElapsedColumn()) as bar:
        job = bar.add_task(f"campaign {args.study}", total=None)

        def progress(done: int, total: int) -> None:
            bar.update(job, completed=done, total=total)

        if args.study == "risk":
            return _risk(args, seeds, settings, progress)
        return _run(args, seeds, settings, progress)


def _run(args: argparse.Namespace, seeds: range, settings: CosimSettings,
         progress: object) -> int:
    from campaigns.engine import paired_tasks, run_tasks
    from campaigns.plots import plot_campaign
    from campaigns.results import (
        failure_rows, fault_table, flight_row, paired_rows, summary_rows, write_csv,
    )

    tasks = paired_tasks(seeds, args.policy, settings)
    results = run_tasks(tasks, workers=args.workers, cluster=args.cluster,
                        progress=progress)  # type: ignore[arg-type]
    out: Path = args.out
    write_csv(out / "flights.csv", [flight_row(r) for r in results])
    summary = summary_rows(results)
    write_csv(out / "summary.csv", summary)
    pairs = [row for a, b in (("replan", "rtl"), ("replan", "none"), ("rtl", "none"))
             if a in args.policy and b in args.policy for row in paired_rows(results, a, b)]
    write_csv(out / "paired.csv", pairs)
    failures = failure_rows(results)
    plot_campaign(results, out)
    (out / "summary.json").write_text(json.dumps(
        {"summary": summary, "paired": pairs, "failures": failures}, indent=1) + "\n",
        encoding="utf-8")
    table = fault_table(summary, pairs)
    (out / "summary.md").write_text(table + "\n", encoding="utf-8")
    _print_table(Console(), summary, pairs)
    print(table)
    for row in failures:
        print(json.dumps(row))
    return 0


def _risk(args: argparse.Namespace, seeds: range, settings: CosimSettings,
          progress: object) -> int:
    from campaigns.results import failure_rows, flight_row, write_csv
    from campaigns.risk import DEFAULT_MARGINS, choose_margin, plot_risk, risk_table, run_risk

    margins = tuple(args.margins) if args.margins else DEFAULT_MARGINS
    tasks, results, points = run_risk(seeds, margins, settings=settings, workers=args.workers,
                                      cluster=args.cluster, progress=progress)  # type: ignore[arg-type]
    out: Path = args.out
    rows = [{**flight_row(r), "margin_frac": "" if t.policy is CampaignPolicy.RTL
             else t.settings.planner.gcs_margin_frac} for t, r in zip(tasks, results, strict=True)]
    write_csv(out / "risk_flights.csv", rows)
    table = [dataclasses.asdict(p) for p in points]
    write_csv(out / "risk.csv", table)
    chosen = choose_margin(points)
    plot_risk(points, out / "risk.png")
    (out / "risk.json").write_text(json.dumps({"points": table, "chosen_margin_frac": chosen},
                                              indent=1) + "\n", encoding="utf-8")
    md = risk_table(points)
    (out / "risk.md").write_text(md + "\n", encoding="utf-8")
    print(md)
    # failure causes per margin (rtl first): cut-offs short of base, collisions, elsewhere
    for t_margin in dict.fromkeys(_margin_of(t) for t in tasks):
        group = [r for t, r in zip(tasks, results, strict=True) if _margin_of(t) == t_margin]
        print(json.dumps({"margin_frac": t_margin, **failure_rows(group)[0]}))
    print(json.dumps({"chosen_margin_frac": chosen}))
    return 0


def _margin_of(task: Task) -> float | str:
    return "rtl" if task.policy is CampaignPolicy.RTL else float(
        task.settings.planner.gcs_margin_frac or 0.0)


def _print_table(console: Console, summary: list[dict[str, object]],
                 pairs: list[dict[str, object]]) -> None:
    from rich.table import Table

    t = Table(title="campaign: safe return (95 % Wilson), reward (95 % t)")
    for col in ("policy", "fault", "n", "safe rate", "reward", "margin med s"):
        t.add_column(col)
    for r in summary:
        t.add_row(str(r["policy"]), str(r["fault_kind"]), str(r["flights"]),
                  f"{r['safe_rate']:.3f} [{r['safe_low']:.3f}, {r['safe_high']:.3f}]",
                  f"{r['reward_mean']:.1f} [{r['reward_low']:.1f}, {r['reward_high']:.1f}]",
                  str(r["margin_s_median"]))
    console.print(t)
    p = Table(title="paired differences (95 % t)")
    for col in ("compare", "fault", "pairs", "reward diff", "safe diff"):
        p.add_column(col)
    for r in pairs:
        p.add_row(str(r["compare"]), str(r["fault_kind"]), str(r["pairs"]),
                  f"{r['reward_diff']:.1f} [{r['reward_diff_low']:.1f}, {r['reward_diff_high']:.1f}]",
                  f"{r['safe_diff']:+.3f} [{r['safe_diff_low']:+.3f}, {r['safe_diff_high']:+.3f}]")
    console.print(p)
