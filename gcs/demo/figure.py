"""The demo's three-panel figure, like the paper's Figure 4, drawn from the simulator's truth logs.

Left: the flight without replanning (the fault, where it failed). Middle: what the replanner saw
and chose (considered/ignored waypoints, the new trajectory). Right: the flight with replanning.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from missions.plotting import draw_environment, draw_path, draw_scenario_wind, save
from missions.scenario import Scenario
from missions.trajectory import environment_nodes, route_polyline


@dataclass(frozen=True, slots=True, kw_only=True)
class Flight:
    """A truth log read back: the track, the mode at each record, and the outcome."""

    east_m: np.ndarray
    north_m: np.ndarray
    t_s: np.ndarray
    flight_s: np.ndarray  # since take-off: the clock fault onsets count on
    modes: tuple[str, ...]
    outcome: dict[str, object]
    events: tuple[dict[str, object], ...]

    def first_airborne_in(self, mode: str, after_flight_s: float = 0.0) -> int | None:
        """The first record in ``mode`` while flying, after ``after_flight_s`` of flight."""
        for k, m in enumerate(self.modes):
            if m.lower() == mode.lower() and self.flight_s[k] > after_flight_s:
                return k
        return None


def read_flight(path: Path) -> Flight:
    east, north, t, flight, modes, events = [], [], [], [], [], []
    outcome: dict[str, object] = {}
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if not line.strip():
            continue
        rec = json.loads(line)
        if "outcome" in rec:
            outcome = rec["outcome"]
            continue
        if rec.get("east_m") is None:
            continue
        east.append(rec["east_m"])
        north.append(rec["north_m"])
        t.append(rec["t_s"])
        flight.append(rec.get("flight_s") or 0.0)
        modes.append(rec["mode"])
        for e in rec.get("events", []):
            events.append({**e, "t_s": rec["t_s"], "east_m": rec["east_m"],
                           "north_m": rec["north_m"]})
    return Flight(east_m=np.array(east), north_m=np.array(north), t_s=np.array(t),
                  flight_s=np.array(flight), modes=tuple(modes), outcome=outcome,
                  events=tuple(events))


def _mark_end(ax: plt.Axes, flight: Flight) -> None:
    result = str(flight.outcome.get("result", ""))
    x, y = flight.outcome.get("east_m"), flight.outcome.get("north_m")
    if x is None or y is None:
        return
    if result == "failed":
        ax.plot(x, y, "rX", ms=13, mew=2.5, label=f"failed: {flight.outcome.get('reason', '')}",
                zorder=6)
    else:
        ax.plot(x, y, "g^", ms=11, label=result.replace("_", " "), zorder=6)


def _mark_fault(ax: plt.Axes, flight: Flight, onset_s: float | None) -> None:
    if onset_s is None or len(flight.flight_s) == 0:
        return
    k = int(np.argmax(flight.flight_s >= onset_s)) if np.any(flight.flight_s >= onset_s) else -1
    ax.plot(flight.east_m[k], flight.north_m[k], "kx", ms=11, mew=2.2,
            label=f"fault at {onset_s:.0f} s", zorder=6)


def figure4(scenario: Scenario, *, without: Flight, with_replan: Flight,
            plan_waypoints: list[str] | None, path: Path) -> Path:
    env = scenario.environment
    onset = scenario.fault.onset_s if scenario.fault is not None else None
    fig, axes = plt.subplots(1, 3, figsize=(18, 4.6))
    left, middle, right = axes
    for ax in axes:
        draw_environment(ax, env, originals=scenario.waypoint_ids, label_waypoints=False)
    draw_scenario_wind(right, scenario)
    draw_path(left, np.column_stack([without.east_m, without.north_m]), color="tab:blue",
              lw=1.3, label="flown")
    _mark_fault(left, without, onset)
    _mark_end(left, without)
    left.set_title("without replanning", fontsize=10)

    hold = with_replan.first_airborne_in("hold", after_flight_s=onset or 0.0)
    if hold is not None and plan_waypoints is not None:
        hover = np.array([with_replan.east_m[hold], with_replan.north_m[hold],
                          env.cruise_alt_m])
        nodes = environment_nodes(env, extra={"HOVER": hover})
        reached = [w for w in scenario.waypoint_ids if w not in plan_waypoints]
        new_route = ["HOVER", *plan_waypoints, env.base.id]
        middle.plot(*hover[:2], "kx", ms=11, mew=2.2, label="hover (replan) point", zorder=6)
        draw_path(middle, route_polyline(nodes, new_route), color="tab:purple", lw=2.0,
                  label="new trajectory")
        originals = set(scenario.waypoint_ids)
        added = [w for w in plan_waypoints if w not in originals]
        for k, w in enumerate(added):
            s = env.waypoint(w)
            middle.plot(s.east_m, s.north_m, "o", color="tab:green", ms=8, zorder=5,
                        label="added alternate" if k == 0 else "_nolegend_")
        del reached
    middle.set_title("replanner: new trajectory (green: added)", fontsize=10)

    draw_path(right, np.column_stack([with_replan.east_m, with_replan.north_m]),
              color="tab:purple", lw=1.3, label="flown")
    _mark_fault(right, with_replan, onset)
    _mark_end(right, with_replan)
    right.set_title("with replanning", fontsize=10)
    for ax in axes:
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.17), ncol=2, fontsize=6)
    fig.suptitle(f"{scenario.name}: {scenario.description}", fontsize=11, y=0.98)
    return save(fig, path)
