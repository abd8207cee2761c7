"""Synthetic replanning problems for the GA tests (until the scenario builder exists)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from gcs.replan.problem import ReplanProblem, Resources

_SPEED_M_S = 10.0
_CRUISE_W = 250.0
_HOVER_W = 220.0
_DWELL_S = 5.0


def _project(points: NDArray[np.float64], poly: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """Distance of each point to the polyline and the arc length of its projection."""
    a, b = poly[:-1], poly[1:]
    seg = b - a
    seg_len = np.linalg.norm(seg, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    rel = points[:, None, :] - a[None]
    t = np.clip((rel * seg[None]).sum(-1) / np.maximum(seg_len**2, 1e-12), 0.0, 1.0)
    foot = a[None] + t[..., None] * seg[None]
    dist = np.linalg.norm(points[:, None, :] - foot, axis=-1)
    k = np.argmin(dist, axis=1)
    rows = np.arange(len(points))
    return dist[rows, k], cum[k] + t[rows, k] * seg_len[k]


def build_synthetic_problem(seed: int = 0, *, n_originals: int = 12, visited: int = 3,
                            n_alternates: int = 40, budget_share: float = 0.8) -> ReplanProblem:
    """A loop of originals around base, replanning after ``visited`` of them.

    Node 0 is the replanning point (on T, just past the last visited original), node 1 the base,
    then the remaining originals, then alternates scattered within ~120 m of T. Legs are directed:
    a steady wind makes the ground speed, hence time and energy, depend on the heading. Dwell at
    the arrival waypoint is in every arc but those into the base. The energy limit is
    ``budget_share`` of what the whole remaining original mission needs.
    """
    rng = np.random.default_rng(seed)
    angles = np.linspace(0.0, 2 * np.pi, n_originals, endpoint=False) + rng.uniform(-0.1, 0.1)
    radius = 250.0 + rng.uniform(-40.0, 40.0, size=n_originals)
    originals_xy = np.c_[radius * np.cos(angles), radius * np.sin(angles)] + [0.0, 300.0]
    base = np.zeros(2)
    trajectory = np.vstack([base, originals_xy, base])
    start_xy = 0.7 * originals_xy[visited - 1] + 0.3 * originals_xy[visited]
    remaining = originals_xy[visited:]
    t_len = np.linalg.norm(np.diff(trajectory, axis=0), axis=1).sum()
    arc_pos = rng.uniform(0.0, t_len, size=n_alternates)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(trajectory, axis=0), axis=1))])
    seg = np.clip(np.searchsorted(cum, arc_pos) - 1, 0, len(trajectory) - 2)
    frac = (arc_pos - cum[seg]) / (cum[seg + 1] - cum[seg])
    on_t = trajectory[seg] + frac[:, None] * (trajectory[seg + 1] - trajectory[seg])
    alternates = on_t + rng.normal(0.0, 60.0, size=(n_alternates, 2))
    xy = np.vstack([start_xy, base, remaining, alternates])
    n = len(xy)
    n_rem = len(remaining)
    rewards = np.r_[0.0, 0.0, np.full(n_rem, 5.0), np.full(n_alternates, 1.0)]
    dist_t, order = _project(xy, trajectory)
    dist_t[2:2 + n_rem] = 0.0
    dist_t[0] = 0.0
    # Alternates behind the replanning point along T cannot be ordered after it; keep them anyway
    # (the GA must cope with any order), but the start sits first and the base last.
    order[0], order[1] = -1.0, t_len + 1.0
    diff = xy[None, :, :] - xy[:, None, :]
    dist = np.linalg.norm(diff, axis=-1)
    heading = np.arctan2(diff[..., 1], diff[..., 0])
    wind = 3.0 * np.array([np.cos(0.6), np.sin(0.6)])
    tail = wind[0] * np.cos(heading) + wind[1] * np.sin(heading)
    ground = _SPEED_M_S + tail
    time_s = np.where(dist > 0, dist / ground, 0.0)
    dwell = np.full(n, _DWELL_S)
    dwell[1] = 0.0
    time_s = time_s + dwell[None, :]
    energy = (time_s - dwell[None, :]) * _CRUISE_W / 3600 + dwell[None, :] * _HOVER_W / 3600
    np.fill_diagonal(dist, 0.0)
    np.fill_diagonal(time_s, 0.0)
    np.fill_diagonal(energy, 0.0)
    full = [0, *range(2, 2 + n_rem), 1]
    legs = list(zip(full[:-1], full[1:]))
    need = np.array([sum(m[a, b] for a, b in legs) for m in (dist, time_s, energy)])
    limits = Resources(distance_m=float(need[0] * 1.5), time_s=float(need[1] * 1.5),
                       energy_wh=float(need[2] * budget_share))
    return ReplanProblem(
        node_ids=tuple(["start", "base", *[f"o{i}" for i in range(n_rem)],
                        *[f"a{i}" for i in range(n_alternates)]]),
        positions_enu_m=np.c_[xy, np.full(n, 30.0)], rewards=rewards, distance_m=dist,
        time_s=time_s, energy_wh=energy, start=0, goal=1, limits=limits,
        candidates=np.arange(2, n), order=order, originals=np.arange(2, 2 + n_rem),
        max_originals=n_rem - 1, distance_to_trajectory_m=dist_t,
    )


@pytest.fixture(scope="session")
def synthetic_problem() -> ReplanProblem:
    return build_synthetic_problem(0)


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)


def make_problem(positions_xy: list[tuple[float, float]], rewards: list[float], *,
                 limit: float, originals: tuple[int, ...] = (), max_originals: int | None = None,
                 dist_to_t: list[float] | None = None) -> ReplanProblem:
    """A hand-checkable problem: node 0 start, node 1 goal; all three resources are the Euclidean
    distance (no dwell), all limited by ``limit``; candidates ordered by index."""
    xy = np.asarray(positions_xy, dtype=np.float64)
    n = len(xy)
    dist = np.linalg.norm(xy[None] - xy[:, None], axis=-1)
    order = np.arange(n, dtype=np.float64)
    order[1] = n
    return ReplanProblem(
        node_ids=tuple(f"n{i}" for i in range(n)), positions_enu_m=np.c_[xy, np.zeros(n)],
        rewards=np.asarray(rewards, dtype=np.float64), distance_m=dist, time_s=dist,
        energy_wh=dist, start=0, goal=1,
        limits=Resources(distance_m=limit, time_s=limit, energy_wh=limit),
        candidates=np.arange(2, n), order=order, originals=np.asarray(originals, dtype=np.int64),
        max_originals=max_originals,
        distance_to_trajectory_m=None if dist_to_t is None else np.asarray(dist_to_t, dtype=float),
    )
