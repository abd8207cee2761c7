"""What `missions show` and `missions validate` report about scenarios and missions."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from missions.errors import MissionsError
from missions.geo import GeodeticOrigin, geodetic_to_enu
from missions.loader import load_scenario
from missions.mission import Mission
from missions.performance import PLANNER_ESTIMATE, FlightCondition, PerformanceParams, dwell_resources, polyline_resources
from missions.scenario import Scenario
from missions.trajectory import (
    RouteEstimate, mission_estimate, original_nodes, original_route_ids, route_polyline,
)


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionSummary:
    items: int
    distance_m: float
    time_s: float
    energy_wh: float


def mission_summary(mission: Mission, params: PerformanceParams = PLANNER_ESTIMATE,
                    condition: FlightCondition | None = None) -> MissionSummary:
    """Distance, time and energy of flying a mission's positional items in order, with dwells.

    Global items are placed relative to the mission's home (or the first item when there is no
    home); legs are straight lines between items, as a vehicle flies them.
    """
    condition = condition or FlightCondition()
    positional = [it for it in mission.items if it.is_global and it.is_nav]
    if not positional:
        return MissionSummary(items=len(mission.items), distance_m=0.0, time_s=0.0, energy_wh=0.0)
    if mission.home is not None:
        origin = GeodeticOrigin(lat_deg=mission.home.lat_deg, lon_deg=mission.home.lon_deg,
                                alt_amsl_m=mission.home.alt_amsl_m)
    else:
        origin = GeodeticOrigin(lat_deg=positional[0].x, lon_deg=positional[0].y, alt_amsl_m=0.0)
    lla = np.array([[it.x, it.y, it.z + origin.alt_amsl_m] for it in positional])
    enu = geodetic_to_enu(origin, lla)
    if mission.home is not None:
        enu = np.vstack([[0.0, 0.0, 0.0], enu])
    d, t, e = polyline_resources(enu, params, condition)
    for it in positional:
        if it.command == 16 and np.isfinite(it.param1) and it.param1 > 0:
            _, dt, de = dwell_resources(it.param1, params, condition)
            t += dt
            e += de
    return MissionSummary(items=len(mission.items), distance_m=d, time_s=t, energy_wh=e)


@dataclass(frozen=True, slots=True, kw_only=True)
class TrajectoryReport:
    name: str
    waypoint_ids: tuple[str, ...]
    estimate: RouteEstimate


def trajectory_reports(scenario: Scenario) -> list[TrajectoryReport]:
    """The planner's estimate of every trajectory of the scenario's environment, in its wind."""
    from dataclasses import replace

    out = []
    for name, ids in scenario.environment.trajectories.items():
        s = replace(scenario, trajectory_name=name, waypoint_ids=ids)
        out.append(TrajectoryReport(name=name, waypoint_ids=ids, estimate=mission_estimate(s)))
    return out


def plot_scenario(scenario: Scenario, path: Path) -> Path:
    import matplotlib.pyplot as plt

    from missions.plotting import draw_environment, draw_path, draw_scenario_wind, save

    env = scenario.environment
    nodes = original_nodes(scenario)
    fig, ax = plt.subplots(figsize=(9, 6.5))
    draw_environment(ax, env, originals=scenario.waypoint_ids)
    draw_path(ax, route_polyline(nodes, original_route_ids(scenario)), color="tab:blue",
              label=f"trajectory {scenario.trajectory_name} ({scenario.direction})")
    if scenario.replan_point is not None:
        p = scenario.replan_point
        ax.plot(p.east_m, p.north_m, "kx", ms=10, mew=2, label="replanning point", zorder=5)
    draw_scenario_wind(ax, scenario)
    ax.set_title(f"{scenario.name}: {scenario.description}", fontsize=9)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, framealpha=0.9)
    return save(fig, path)


@dataclass(frozen=True, slots=True, kw_only=True)
class DwellSummary:
    """The holds of a scenario's mission waypoints: each waypoint's own, else the default."""

    waypoints: int
    total_s: float
    min_s: float
    max_s: float
    default_s: float  # the scenario's replanning.dwell_s
    defaulted: int  # waypoints that name no dwell of their own

    def describe(self) -> str:
        """E.g. "dwell 1045 s over 12 waypoints (15-145 s each)", naming any defaulted ones."""
        each = f"{self.min_s:g} s each" if self.min_s == self.max_s else (
            f"{self.min_s:g}-{self.max_s:g} s each")
        text = f"dwell {self.total_s:g} s over {self.waypoints} waypoints ({each}"
        if self.defaulted:
            text += f"; {self.defaulted} at the default {self.default_s:g} s"
        return text + ")"


def dwell_summary(scenario: Scenario) -> DwellSummary:
    """The dwell the original mission holds at its waypoints (per waypoint, with the default
    where a waypoint names none); an empty mission holds nothing."""
    env, default = scenario.environment, scenario.replanning.dwell_s
    ids = scenario.waypoint_ids
    dwells = [env.dwell_s(w, default) for w in ids]
    return DwellSummary(
        waypoints=len(ids), total_s=float(sum(dwells)), min_s=min(dwells, default=0.0),
        max_s=max(dwells, default=0.0), default_s=default,
        defaulted=sum(1 for w in ids if env.waypoint(w).dwell_s is None))


def show_scenario(name_or_path: str, *, plot_path: Path | None, console: Any) -> int:
    """See missions.console.show_scenario (rich lives there)."""
    from missions.console import show_scenario as show

    return show(name_or_path, plot_path=plot_path, console=console)


def validate_scenario(name_or_path: str) -> list[str]:
    """Problems with a scenario file, as `FILE: FIELD: problem` lines (empty when valid)."""
    try:
        load_scenario(name_or_path)
    except MissionsError as exc:
        return [str(exc)]
    return []
