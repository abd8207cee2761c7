"""`gcs campaign`: Monte Carlo flights under each policy, and `gcs campaign risk`.

    gcs campaign --scenarios 200 --policy replan rtl none --workers 2 --out out/campaign
    gcs campaign --scenarios 200 --cluster tcp://10.0.0.5:8786 --out out/campaign
    gcs campaign risk --scenarios 300 --margins 0.16 0.20 0.24 0.30 --workers 2 --out out/risk

Draw seeds are ``--seed``, ``--seed + 1``, ...; the same seed is the same flight anywhere.
stdout carries the results (tables, or with ``--json`` one JSON object); the progress bar and
the "wrote FILE" notices go to stderr. The parser imports only light modules; the co-simulation,
rich and the engine load in the handler.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from campaigns.policy_names import CampaignPolicy
from gcs.solvers import DEFAULT_SOLVER, SOLVERS
from missions.cli_common import add_json_option, json_on_stdout, write_json
from missions.exit_codes import ExitCode

if TYPE_CHECKING:
    from rich.console import Console

    from campaigns.cosim import CosimSettings
    from campaigns.engine import Task

Progress = Callable[[int, int], None]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("campaign", help="Monte Carlo fault campaigns (none / rtl / replan)",
                       description="Monte Carlo fault campaigns, flown in process: results on "
                                   "stdout, CSV/JSON/figures under --out, progress on stderr.")
    p.add_argument("study", nargs="?", choices=("run", "risk"), default="run",
                   help="run: flights per policy (default); risk: safe return against margin")
    p.add_argument("--scenarios", type=int, required=True, metavar="N", help="draws to fly")
    p.add_argument("--policy", nargs="+", default=["replan", "rtl", "none"],
                   choices=[c.value for c in CampaignPolicy],
                   help="policies to fly each draw under (default: all three)")
    p.add_argument("--planner", choices=SOLVERS, default=DEFAULT_SOLVER,
                   help=f"the GCS model's solver (default {DEFAULT_SOLVER})")
    p.add_argument("--generations", type=int, default=100, help="the GA's generation cap")
    p.add_argument("--margin", type=float, default=None, help="GCS margin (default: scenario's)")
    p.add_argument("--margins", type=float, nargs="+", default=None, help="risk: margins to try")
    p.add_argument("--workers", type=int, default=None, metavar="K",
                   help="worker processes (default: one per core)")
    p.add_argument("--cluster", default=None, metavar="ADDRESS",
                   help="Dask scheduler address (tcp://host:8786), or 'local' for a LocalCluster")
    p.add_argument("--base-scenario", default="default", metavar="NAME",
                   help="the shipped scenario whose environment, vehicle and replanning settings "
                        "every draw shares (default, district, city; default: default)")
    p.add_argument("--seed", type=int, default=0, help="first draw seed")
    p.add_argument("--out", type=Path, default=Path("out/campaign"), metavar="DIR",
                   help="CSV, JSON, markdown and figures go here (default out/campaign)")
    add_json_option(p, "the results (summary.json's or risk.json's content)")
    p.set_defaults(handler=_handle)


Study = Callable[[argparse.Namespace, range, "CosimSettings", Progress],
                 tuple[dict[str, object], list[Path]]]


def _handle(args: argparse.Namespace) -> int:
    settings = _settings(args)
    seeds = range(args.seed, args.seed + args.scenarios)
    study: Study = _risk if args.study == "risk" else _run
    with _progress_bar(f"campaign {args.study}") as progress:
        doc, written = study(args, seeds, settings, progress)
    _notice(written)
    if args.json is not None:
        write_json(doc, args.json)
    if not json_on_stdout(args):
        (_report_risk if args.study == "risk" else _report_run)(doc)
    return ExitCode.OK


def _settings(args: argparse.Namespace) -> CosimSettings:
    """The co-simulation's settings from the flags; exit 2 (ArgumentError) on a bad one."""
    from campaigns.cosim import CosimSettings
    from campaigns.planner import PlannerSettings
    from missions.cli_common import ArgumentError

    if args.json in ("run", "risk"):
        # `--json risk` reads "risk" as --json's FILE (nargs='?'), then runs the default study.
        raise ArgumentError(f"--json took {args.json!r} as its FILE; write the study first "
                            f"(gcs campaign {args.json} --json), or --json=./{args.json}")
    if args.scenarios < 1:
        raise ArgumentError(f"--scenarios must be >= 1, got {args.scenarios}")
    if args.workers is not None and args.workers < 1:
        raise ArgumentError(f"--workers must be >= 1, got {args.workers}")
    try:
        planner = PlannerSettings(solver=args.planner, max_generations=args.generations,
                                  gcs_margin_frac=args.margin)
    except ValueError as exc:
        raise ArgumentError(str(exc)) from exc
    from missions.loader import scenario_names

    if args.base_scenario not in scenario_names():
        raise ArgumentError(f"--base-scenario: no shipped scenario {args.base_scenario!r} "
                            f"(one of {', '.join(scenario_names())})")
    return dataclasses.replace(CosimSettings(), planner=planner,
                               base_scenario=args.base_scenario)


@contextmanager
def _progress_bar(title: str) -> Iterator[Progress]:
    """A progress bar on stderr (stdout is the results'): ``progress(done, total)``."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, TimeElapsedColumn
    from rich.progress import Progress as Bar

    with Bar("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
             TimeElapsedColumn(), console=Console(stderr=True)) as bar:
        job = bar.add_task(title, total=None)

        def progress(done: int, total: int) -> None:
            bar.update(job, completed=done, total=total)

        yield progress


def _notice(paths: list[Path]) -> None:
    """What was written where: a diagnostic, on stderr, once the progress bar is done."""
    from rich.console import Console

    Console(stderr=True).print("wrote " + ", ".join(str(p) for p in paths), markup=False)


def _data_console() -> Console:
    """stdout's console; piped, 140 columns so the tables are not folded at rich's 80."""
    from rich.console import Console

    return Console(width=None if sys.stdout.isatty() else 140)


def _run(args: argparse.Namespace, seeds: range, settings: CosimSettings,
         progress: Progress) -> tuple[dict[str, object], list[Path]]:
    """Fly every draw under every policy; write CSV, JSON, markdown and figures; the summary."""
    from campaigns.engine import paired_tasks, run_tasks
    from campaigns.plots import plot_campaign
    from campaigns.results import (
        failure_rows, fault_table, flight_row, paired_rows, summary_rows, write_csv,
    )

    tasks = paired_tasks(seeds, args.policy, settings)
    results = run_tasks(tasks, workers=args.workers, cluster=args.cluster, progress=progress)
    out: Path = args.out
    write_csv(out / "flights.csv", [flight_row(r) for r in results])
    summary = summary_rows(results)
    write_csv(out / "summary.csv", summary)
    pairs = [row for a, b in (("replan", "rtl"), ("replan", "none"), ("rtl", "none"))
             if a in args.policy and b in args.policy for row in paired_rows(results, a, b)]
    write_csv(out / "paired.csv", pairs)
    doc: dict[str, object] = {"summary": summary, "paired": pairs,
                              "failures": failure_rows(results)}
    plot_campaign(results, out)
    (out / "summary.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    (out / "summary.md").write_text(fault_table(summary, pairs) + "\n", encoding="utf-8")
    return doc, [out / n for n in ("flights.csv", "summary.csv", "paired.csv", "summary.json",
                                   "summary.md")]


def _risk(args: argparse.Namespace, seeds: range, settings: CosimSettings,
          progress: Progress) -> tuple[dict[str, object], list[Path]]:
    """Fly the draws at each margin (and rtl); write CSV, JSON, markdown and the figure."""
    from campaigns.results import failure_rows, flight_row, write_csv
    from campaigns.risk import DEFAULT_MARGINS, choose_margin, plot_risk, risk_table, run_risk

    margins = tuple(args.margins) if args.margins else DEFAULT_MARGINS
    tasks, results, points = run_risk(seeds, margins, settings=settings, workers=args.workers,
                                      cluster=args.cluster, progress=progress)
    out: Path = args.out
    rows = [{**flight_row(r), "margin_frac": "" if t.policy is CampaignPolicy.RTL
             else t.settings.planner.gcs_margin_frac} for t, r in zip(tasks, results, strict=True)]
    write_csv(out / "risk_flights.csv", rows)
    table = [dataclasses.asdict(p) for p in points]
    write_csv(out / "risk.csv", table)
    plot_risk(points, out / "risk.png")
    # failure causes per margin (rtl first): cut-offs short of base, collisions, elsewhere
    failures = [{"margin_frac": m, **failure_rows(
        [r for t, r in zip(tasks, results, strict=True) if _margin_of(t) == m])[0]}
        for m in dict.fromkeys(_margin_of(t) for t in tasks)]
    doc: dict[str, object] = {"points": table, "chosen_margin_frac": choose_margin(points),
                              "failures": failures}
    (out / "risk.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    (out / "risk.md").write_text(risk_table(points) + "\n", encoding="utf-8")
    return doc, [out / n for n in ("risk_flights.csv", "risk.csv", "risk.png", "risk.json",
                                   "risk.md")]


def _margin_of(task: Task) -> float | str:
    return "rtl" if task.policy is CampaignPolicy.RTL else float(
        task.settings.planner.gcs_margin_frac or 0.0)


def _report_run(doc: dict[str, object]) -> None:
    """The human view of a run on stdout: summary, paired differences, failure causes."""
    console = _data_console()
    for table in (_summary_table(doc["summary"]), _paired_table(doc["paired"]),  # type: ignore[arg-type]
                  _failure_table(doc["failures"], "policy")):  # type: ignore[arg-type]
        console.print(table)


def _report_risk(doc: dict[str, object]) -> None:
    """The human view of a risk study on stdout: the table, failure causes, the margin chosen."""
    from campaigns.risk import RiskPoint, risk_table

    console = _data_console()
    points = [RiskPoint(**p) for p in doc["points"]]  # type: ignore[attr-defined]
    console.print(risk_table(points), markup=False)
    console.print(_failure_table(doc["failures"], "margin_frac"))  # type: ignore[arg-type]
    console.print(f"chosen margin: {doc['chosen_margin_frac']}", markup=False)


def _summary_table(summary: list[dict[str, object]]) -> object:
    from rich.table import Table

    t = Table(title="campaign: safe return (95 % Wilson), reward (95 % t)")
    for col in ("policy", "fault", "n", "safe rate", "reward", "margin med s"):
        t.add_column(col)
    for r in summary:
        t.add_row(str(r["policy"]), str(r["fault_kind"]), str(r["flights"]),
                  f"{r['safe_rate']:.3f} [{r['safe_low']:.3f}, {r['safe_high']:.3f}]",
                  f"{r['reward_mean']:.1f} [{r['reward_low']:.1f}, {r['reward_high']:.1f}]",
                  str(r["margin_s_median"]))
    return t


def _paired_table(pairs: list[dict[str, object]]) -> object:
    from rich.table import Table

    p = Table(title="paired differences (95 % t)")
    for col in ("compare", "fault", "pairs", "reward diff", "safe diff"):
        p.add_column(col)
    for r in pairs:
        p.add_row(str(r["compare"]), str(r["fault_kind"]), str(r["pairs"]),
                  f"{r['reward_diff']:.1f} [{r['reward_diff_low']:.1f}, {r['reward_diff_high']:.1f}]",
                  f"{r['safe_diff']:+.3f} [{r['safe_diff_low']:+.3f}, {r['safe_diff_high']:+.3f}]")
    return p


def _failure_table(rows: list[dict[str, object]], key: str) -> object:
    """One row per policy (or margin): flights, how many were unsafe, and why."""
    from rich.table import Table

    t = Table(title="flights that did not get home safely, by cause")
    for col in (key.replace("_", " "), "flights", "unsafe", "causes"):
        t.add_column(col)
    fixed = {key, "policy", "flights", "unsafe"}
    for r in rows:
        causes = ", ".join(f"{k} {v}" for k, v in r.items() if k not in fixed) or "-"
        t.add_row(str(r[key]), str(r["flights"]), str(r["unsafe"]), causes)
    return t
