"""A plan drawn like the paper's Figures 4, 6 and 7: considered and ignored waypoints, the
remaining original trajectory, the new one, the hover point."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from gcs.planning import PlanOutcome, route_ids
from gcs.replan.build import BuiltProblem
from missions.plotting import draw_environment, draw_path, draw_scenario_wind, save
from missions.scenario import Scenario
from missions.trajectory import route_polyline


def draw_plan(ax: plt.Axes, scenario: Scenario, built: BuiltProblem, result: PlanOutcome,
              *, cutoff_m: float | None) -> None:
    env = scenario.environment
    p = built.problem
    draw_environment(ax, env, originals=scenario.waypoint_ids, label_waypoints=True)
    considered = set(p.within_cutoff(cutoff_m).candidates.tolist()) if cutoff_m else set(
        p.candidates.tolist())
    ring_labels = {True: f"considered (within the {cutoff_m:g} m cutoff)" if cutoff_m
                   else "considered", False: "ignored (beyond the cutoff)"}
    seen: set[bool] = set()
    for i in p.candidates:
        xy = p.positions_enu_m[i]
        inside = int(i) in considered
        ax.plot(xy[0], xy[1], "o", mfc="none", ms=9, mew=1.0,
                color="tab:green" if inside else "tab:red", zorder=3,
                label="_nolegend_" if inside in seen else ring_labels[inside])
        seen.add(inside)
    remaining = [p.node_ids[p.start], *built.remaining_ids, p.node_ids[p.goal]]
    draw_path(ax, route_polyline(built.nodes, remaining), color="tab:blue", ls="--", lw=1.0,
              label="remaining original trajectory")
    if result.feasible:
        draw_path(ax, route_polyline(built.nodes, route_ids(built, result)), color="tab:purple",
                  lw=2.0, label=f"new trajectory (reward {result.reward:g})")
    for k, w in enumerate(result.dropped):
        site = env.waypoint(w)
        ax.plot(site.east_m, site.north_m, "o", color="tab:red", ms=8, zorder=4,
                label="dropped original" if k == 0 else "_nolegend_")
    for k, w in enumerate(result.added):
        site = env.waypoint(w)
        ax.plot(site.east_m, site.north_m, "o", color="tab:green", ms=8, zorder=4,
                label="added alternate" if k == 0 else "_nolegend_")
    start = p.positions_enu_m[p.start]
    ax.plot(start[0], start[1], "kx", ms=11, mew=2.2, label="hover (replanning) point", zorder=5)
    draw_scenario_wind(ax, scenario)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, framealpha=0.9)


def plot_plan(scenario: Scenario, built: BuiltProblem, result: PlanOutcome, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(9, 6.5))
    cutoff = scenario.replanning.cutoff_m if "A" in result.mods else None
    draw_plan(ax, scenario, built, result, cutoff_m=cutoff)
    ax.set_title(f"{scenario.name}: {result.solver} [{result.mods}] kept {len(result.kept)}, "
                 f"dropped {len(result.dropped)}, added {len(result.added)}", fontsize=9)
    return save(fig, path)
