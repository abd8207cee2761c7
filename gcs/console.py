"""Rich views for the ground station (with gcs/services/console.py and the benchmarks, the only
gcs modules that import rich)."""

from __future__ import annotations

import sys
from pathlib import Path

from rich.console import Console
from rich.table import Table

from gcs.planning import PlanOutcome
from missions.scenario import Scenario


def print_plan(scenario: Scenario, result: PlanOutcome, *, plot: Path | None = None,
               console: Console | None = None) -> None:
    console = console or Console()
    title = (f"{scenario.name}: {result.solver}"
             + (f" [{result.mods}]" if "ga" in result.solver.split("+") else "")
             + f", order {result.order}")
    table = Table(title=title)
    table.add_column("waypoints")
    table.add_column("ids")
    table.add_row("kept", ", ".join(result.kept) or "-")
    table.add_row("dropped", ", ".join(result.dropped) or "-")
    table.add_row("added", ", ".join(result.added) or "-")
    table.add_row("flown", " -> ".join(["START", *result.waypoints, "BASE"]))
    console.print(table)
    res = Table(title="resources")
    for col in ("", "distance m", "flight time s", "energy Wh"):
        res.add_column(col)
    u, lim = result.resources_used, result.limits
    res.add_row("used", f"{u.distance_m:.0f}", f"{u.time_s:.0f}", f"{u.energy_wh:.2f}")
    res.add_row("limit", f"{lim.distance_m:.0f}", f"{lim.time_s:.0f}", f"{lim.energy_wh:.2f}")
    console.print(res)
    extra = ""
    if result.solver == "exact":
        extra = f", optimal {result.optimal}, bound {result.bound:g}, gap {result.gap:.2%}"
    if result.generations is not None:
        extra += f", {result.generations} generations"
    console.print(f"reward [bold]{result.reward:g}[/bold]; runtime {result.runtime_s:.3f} s{extra}")
    if not result.feasible:
        console.print(f"[red]no feasible plan[/red]: {result.fallback.replace('_', ' ')}"
                      if result.fallback else "[red]no feasible plan[/red]")
    if plot is not None:
        print(f"wrote {plot}", file=sys.stderr)  # a notice, not data: stdout keeps the plan


def new_console(*, stderr: bool = False, quiet: bool = False) -> Console:
    """The console other gcs modules print through (so only this module imports rich): stdout
    for data, ``stderr`` for progress and notices; ``quiet`` prints nothing (stdout is JSON's)."""
    return Console(stderr=stderr, quiet=quiet)


def print_demo(scenario: Scenario, runs: list[dict[str, object]], *,
               console: Console | None = None) -> None:
    """The demo's side-by-side table: without and with replanning."""
    console = console or Console()
    table = Table(title=f"{scenario.name}: {scenario.description}")
    table.add_column("")
    for run in runs:
        table.add_column("with replanning" if run["replanning"] else "without replanning")

    def row(label: str, fmt: object) -> None:
        table.add_row(label, *(fmt(r) for r in runs))  # type: ignore[operator]

    row("outcome", lambda r: str(r["outcome"]).replace("_", " ")
        + (f" ({r['reason']})" if r["outcome"] == "failed" else ""))
    row("waypoints reached", lambda r: f"{len(r['waypoints_reached'])}")
    row("reward", lambda r: f"{r['reward']:g}")
    row("flight time left at landing", lambda r: f"{r['margin_s']:.0f} s")
    row("replan latency", lambda r: "-" if not r["replanning"] else (
        f"{r['replan_latency_s']:.2f} s" if r.get("replan_latency_s") is not None else "none"))
    console.print(table)
