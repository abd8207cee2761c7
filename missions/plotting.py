"""Figures of the environment, trajectories and plans (matplotlib, headless Agg).

Every mark drawn here carries a legend label (first of its kind only), so a figure built from
these pieces reads without its caption: buildings that block the cruise altitude and those
flown over, the inflated clearance, original and alternate waypoints, the base, the wind and the
direction of travel along each path.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from missions.environment import Environment  # noqa: E402
from missions.scenario import Scenario  # noqa: E402

OBSTACLE_LABEL = "building above cruise altitude (obstacle)"
LOW_BUILDING_LABEL = "building below cruise altitude"
CLEARANCE_LABEL = "obstacle with its clearance"
ORIGINAL_LABEL = "original waypoint (reward 5)"
ALTERNATE_LABEL = "alternate waypoint (reward 1)"
BASE_LABEL = "base"


class _FirstLabel:
    """Hands out each legend label once, so a legend lists a kind of mark, not every mark."""

    def __init__(self) -> None:
        self._used: set[str] = set()

    def __call__(self, label: str) -> str:
        if label in self._used:
            return "_nolegend_"
        self._used.add(label)
        return label


def draw_environment(ax: Axes, env: Environment, *, originals: Sequence[str] = (),
                     label_waypoints: bool = True) -> None:
    once = _FirstLabel()
    obstacle_ids = {b.id for b in env.obstacles()}
    for b in env.buildings:
        tall = b.id in obstacle_ids
        ax.add_patch(Polygon(b.footprint_enu_m, closed=True, facecolor="0.35" if tall else "0.8",
                             edgecolor="0.2", lw=0.6, zorder=1,
                             label=once(OBSTACLE_LABEL if tall else LOW_BUILDING_LABEL)))
    for poly in env.inflated_obstacles():
        ax.add_patch(Polygon(poly, closed=True, fill=False, edgecolor="0.5", lw=0.5, ls="--",
                             zorder=1, label=once(CLEARANCE_LABEL)))
    orig = set(originals)
    for w in env.waypoints:
        is_orig = w.id in orig
        ax.plot(w.east_m, w.north_m, "o", ms=6 if is_orig else 4,
                color="tab:blue" if is_orig else "0.55", zorder=3,
                label=once(ORIGINAL_LABEL if is_orig else ALTERNATE_LABEL))
        if label_waypoints:
            ax.annotate(w.id, (w.east_m, w.north_m), fontsize=5, xytext=(2, 2),
                        textcoords="offset points", zorder=4)
    ax.plot(env.base.east_m, env.base.north_m, "s", ms=9, color="tab:green", zorder=4,
            label=BASE_LABEL)
    ax.annotate("base", (env.base.east_m, env.base.north_m), fontsize=7, xytext=(4, -10),
                textcoords="offset points")
    e0, e1, n0, n1 = env.area_enu_m
    ax.set_xlim(e0 - 5, e1 + 5)
    ax.set_ylim(n0 - 5, n1 + 5)
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")


def wind_label(speed_m_s: float, from_deg: float) -> str:
    return f"wind {speed_m_s:.1f} m/s from {from_deg % 360:.0f}°"


def draw_wind(ax: Axes, *, wind_east_m_s: float, wind_north_m_s: float, from_deg: float) -> None:
    """A small compass outside the map's lower right corner: an arrow pointing where the wind
    blows, north marked, and the speed with the direction it blows from (meteorological
    convention, as scenarios give it)."""
    speed = math.hypot(wind_east_m_s, wind_north_m_s)
    inset = ax.inset_axes((1.03, 0.0, 0.16, 0.16))
    inset.set_xlim(-1.3, 1.3)
    inset.set_ylim(-1.3, 1.3)
    inset.set_aspect("equal")
    inset.axis("off")
    inset.add_patch(plt.Circle((0.0, 0.0), 1.0, fill=False, ec="0.6", lw=0.8))
    inset.text(0.0, 1.12, "N", ha="center", va="bottom", fontsize=7)
    if speed > 0.0:
        u = np.array([wind_east_m_s, wind_north_m_s]) / speed
        inset.annotate("", xy=tuple(0.85 * u), xytext=tuple(-0.85 * u),
                       arrowprops={"arrowstyle": "-|>", "color": "tab:cyan", "lw": 2.0,
                                   "shrinkA": 0, "shrinkB": 0})
    inset.text(0.0, -1.2, wind_label(speed, from_deg), ha="center", va="top", fontsize=7)


def draw_scenario_wind(ax: Axes, scenario: Scenario) -> None:
    east, north = scenario.wind.velocity_en_m_s(scenario.vehicle.planner_params)
    draw_wind(ax, wind_east_m_s=east, wind_north_m_s=north, from_deg=scenario.wind.from_deg)


def direction_arrows(points_enu_m: NDArray[np.float64], *, count: int = 6
                     ) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """(tail, tip) pairs at ``count`` evenly spaced distances along a polyline, each pointing
    the way it is flown; none for a path of no length."""
    pts = np.asarray(points_enu_m, dtype=float)[:, :2]
    if len(pts) < 2:
        return []
    seg = np.diff(pts, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    total = float(seg_len.sum())
    if total <= 0.0:
        return []
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    arrows = []
    for s in total * (np.arange(count) + 0.5) / count:
        k = min(int(np.searchsorted(cum, s, side="right")) - 1, len(seg) - 1)
        while seg_len[k] == 0.0:
            k -= 1
        unit = seg[k] / seg_len[k]
        here = pts[k] + unit * (s - cum[k])
        arrows.append((here - unit * max(0.02 * total, 1.0), here))
    return arrows


def draw_path(ax: Axes, points_enu_m: NDArray[np.float64], *, color: str, label: str,
              lw: float = 1.4, ls: str = "-") -> None:
    """The path, with arrowheads along it showing the direction of travel."""
    pts = np.asarray(points_enu_m)
    ax.plot(pts[:, 0], pts[:, 1], ls, color=color, lw=lw, label=label, zorder=2)
    for tail, tip in direction_arrows(pts):
        ax.annotate("", xy=tuple(tip), xytext=tuple(tail),
                    arrowprops={"arrowstyle": "-|>", "color": color, "lw": lw,
                                "mutation_scale": 12, "shrinkA": 0, "shrinkB": 0}, zorder=2)


def save(fig: plt.Figure, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150, bbox_inches="tight")
    plt.close(fig)
    return path
