"""Rich views of the shared domain (the only missions module besides cli.py that imports rich)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
from rich.table import Table

from missions.loader import load_scenario
from missions.report import dwell_summary, plot_scenario, trajectory_reports


def show_scenario(name_or_path: str, *, plot_path: Path | None, console: Any) -> int:
    """Print the scenario and its trajectories' estimated flight times; optionally plot it."""
    scenario = load_scenario(name_or_path)
    env = scenario.environment
    console.print(f"[bold]{scenario.name}[/bold]: {scenario.description}")
    console.print(f"environment {env.name}: {env.area_m2:,.0f} m^2, {len(env.buildings)} buildings "
                  f"({len(env.obstacles())} obstacles at flight level), {len(env.waypoints)} "
                  f"waypoints, base {env.base.id}; origin {env.origin.lat_deg:.6f}, "
                  f"{env.origin.lon_deg:.6f}, {env.origin.alt_amsl_m:.1f} m AMSL")
    east, north = scenario.wind.velocity_en_m_s(scenario.vehicle.planner_params)
    # Each waypoint holds its own dwell (the scenario's dwell_s only fills in where a waypoint
    # names none), so the line sums them rather than quoting the default.
    console.print(f"wind {scenario.wind.force_n} N from {scenario.wind.from_deg} deg "
                  f"({np.hypot(east, north):.2f} m/s); cruise "
                  f"{scenario.vehicle.planner_params.cruise_speed_m_s} m/s ground speed; "
                  f"{dwell_summary(scenario).describe()}")
    table = Table(title="trajectories (planner's estimate)")
    for col in ("trajectory", "waypoints", "distance m", "flight time", "energy Wh"):
        table.add_column(col)
    for rep in trajectory_reports(scenario):
        mark = " *" if rep.name == scenario.trajectory_name else ""
        t = rep.estimate.time_s
        table.add_row(rep.name + mark, str(len(rep.waypoint_ids)), f"{rep.estimate.distance_m:.0f}",
                      f"{t / 60:.1f} min ({t:.0f} s)", f"{rep.estimate.energy_wh:.1f}")
    console.print(table)
    if scenario.fault is not None:
        f = scenario.fault
        console.print(f"fault: {f.type.value} magnitude {f.magnitude} at {f.onset_s} s")
    if plot_path is not None:
        # A notice, not data: stdout keeps the tables.
        print(f"wrote {plot_scenario(scenario, plot_path)}", file=sys.stderr)
    return 0


