"""Figures of the environment, trajectories and plans (matplotlib, headless Agg)."""

from __future__ import annotations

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


def draw_environment(ax: Axes, env: Environment, *, originals: Sequence[str] = (),
                     label_waypoints: bool = True) -> None:
    obstacle_ids = {b.id for b in env.obstacles()}
    for b in env.buildings:
        tall = b.id in obstacle_ids
        ax.add_patch(Polygon(b.footprint_enu_m, closed=True, facecolor="0.35" if tall else "0.8",
                             edgecolor="0.2", lw=0.6, zorder=1))
    for poly in env.inflated_obstacles():
        ax.add_patch(Polygon(poly, closed=True, fill=False, edgecolor="0.5", lw=0.5, ls="--",
                             zorder=1))
    orig = set(originals)
    for w in env.waypoints:
        is_orig = w.id in orig
        ax.plot(w.east_m, w.north_m, "o", ms=6 if is_orig else 4,
                color="tab:blue" if is_orig else "0.55", zorder=3)
        if label_waypoints:
            ax.annotate(w.id, (w.east_m, w.north_m), fontsize=5, xytext=(2, 2),
                        textcoords="offset points", zorder=4)
    ax.plot(env.base.east_m, env.base.north_m, "s", ms=9, color="tab:green", zorder=4)
    ax.annotate("base", (env.base.east_m, env.base.north_m), fontsize=7, xytext=(4, -10),
                textcoords="offset points")
    e0, e1, n0, n1 = env.area_enu_m
    ax.set_xlim(e0 - 5, e1 + 5)
    ax.set_ylim(n0 - 5, n1 + 5)
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")


def draw_path(ax: Axes, points_enu_m: NDArray[np.float64], *, color: str, label: str,
              lw: float = 1.4, ls: str = "-") -> None:
    pts = np.asarray(points_enu_m)
    ax.plot(pts[:, 0], pts[:, 1], ls, color=color, lw=lw, label=label, zorder=2)


def save(fig: plt.Figure, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150, bbox_inches="tight")
    plt.close(fig)
    return path
