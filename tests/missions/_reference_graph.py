"""The uncached, per-pair build of the path graph, without the static cache and the
vectorised path reconstruction: the reference the equality tests and bench/bench_build.py
compare the real build against. Not used by the product."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

import missions.trajectory
from missions.environment import Environment
from missions.geometry import points_inside, segments_blocked
from missions.graph import VERTEX_CLEARANCE_M, LegResources, Paths, UnreachableError, ground_nodes
from missions.performance import FlightCondition, PerformanceParams, segment_resources


def _visibility_edges(points: NDArray[np.float64], polygons: list[NDArray[np.float64]]
                      ) -> NDArray[np.float64]:
    k = len(points)
    ii, jj = np.triu_indices(k, 1)
    a, b = points[ii], points[jj]
    blocked = np.zeros(len(ii), dtype=bool)
    for poly in polygons:
        lo, hi = poly.min(axis=0), poly.max(axis=0)
        near = ~((np.maximum(a, b) < lo).any(axis=1) | (np.minimum(a, b) > hi).any(axis=1))
        near &= ~blocked
        if near.any():
            blocked[near] |= segments_blocked(a[near], b[near], poly)
    w = np.full((k, k), 0.0)
    length = np.linalg.norm(b - a, axis=1)
    ok = ~blocked
    w[ii[ok], jj[ok]] = np.maximum(length[ok], 1e-9)
    w[jj[ok], ii[ok]] = np.maximum(length[ok], 1e-9)
    return w


def _flown_points(path: NDArray[np.float64], *, into_ground: bool, out_of_ground: bool
                 ) -> NDArray[np.float64]:
    """A leg's polyline as flown: a landing leg's last point repeated at the transit altitude
    before it (down at the end), a take-off leg's first point at the cruise altitude after it."""
    if into_ground:
        return np.concatenate([path[:-1], [[*path[-1, :2], path[-2, 2]]], path[-1:]])
    if out_of_ground:
        return np.concatenate([path[:1], [[*path[0, :2], path[1, 2]]], path[1:]])
    return path


def reference_build_paths(env: Environment, node_ids: tuple[str, ...],
                          positions_enu_m: NDArray[np.float64]) -> Paths:
    """Shortest obstacle-free paths between all ordered pairs, rebuilt from scratch per call."""
    pos = np.asarray(positions_enu_m, dtype=np.float64)
    blocked = env.blocked_points(pos)
    if blocked.any():
        bad = [node_ids[i] for i in np.flatnonzero(blocked)]
        raise UnreachableError(f"nodes inside an inflated obstacle: {', '.join(bad)}")
    obstacles = env.inflated_obstacles()
    corners = env.inflated_obstacles(extra_m=VERTEX_CLEARANCE_M)
    corner_pts = np.concatenate(corners) if corners else np.zeros((0, 2))
    if len(corner_pts):
        inside = np.zeros(len(corner_pts), dtype=bool)
        for poly in obstacles:
            inside |= points_inside(corner_pts, poly)
        corner_pts = corner_pts[~inside]
    vertices = np.concatenate([pos[:, :2], corner_pts])
    weights = _visibility_edges(vertices, obstacles)
    dist, pred = shortest_path(csr_matrix(weights), method="D", directed=False,
                               return_predecessors=True, indices=np.arange(len(pos)))
    n = len(pos)
    horizontal = dist[:, :n]
    if not np.all(np.isfinite(horizontal)):
        i, j = np.argwhere(~np.isfinite(horizontal))[0]
        raise UnreachableError(f"no obstacle-free path from {node_ids[i]} to {node_ids[j]}")
    return Paths(node_ids=tuple(node_ids), positions_enu_m=pos, vertices_2d=vertices,
                 node_vertex=np.arange(n), predecessors=pred.astype(np.int32), vertex_dist_m=dist,
                 horizontal_m=horizontal, ground=ground_nodes(env, node_ids))


def reference_segments(paths: Paths) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                               NDArray[np.int64]]:
    """Every pair's flown segments, built pair by pair from ``Paths.path``."""
    n = len(paths.node_ids)
    starts, ends, owner = [], [], []
    for i in range(n):
        for j in range(n):
            if i != j:
                pts = _flown_points(paths.path(i, j), into_ground=bool(paths.ground[j]),
                                    out_of_ground=bool(paths.ground[i]))
                starts.append(pts[:-1])
                ends.append(pts[1:])
                owner.append(np.full(len(pts) - 1, i * n + j, dtype=np.int64))
    if not starts:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    return np.concatenate(starts), np.concatenate(ends), np.concatenate(owner)


def reference_leg_resources(paths: Paths, params: PerformanceParams, condition: FlightCondition
                            ) -> LegResources:
    """Every pair's resources as the plain sum of its segments' (the definition)."""
    n = len(paths.node_ids)
    starts, ends, owner = reference_segments(paths)
    d, t, e = (np.bincount(owner, weights=w, minlength=n * n).reshape(n, n)
               for w in segment_resources(starts, ends, params, condition))
    return LegResources(distance_m=d, time_s=t, energy_wh=e)


@contextmanager
def reference_paths() -> Iterator[None]:
    """Within the block, every environment_nodes (hence build_problem) uses the reference."""
    saved = missions.trajectory.build_paths
    missions.trajectory.build_paths = reference_build_paths
    try:
        yield
    finally:
        missions.trajectory.build_paths = saved


def random_environment(seed: int, *, n_buildings: int = 12, n_waypoints: int = 30) -> Environment:
    """A random environment: rotated rectangular buildings (some overlapping) and waypoints
    outside their inflated footprints."""
    from missions.environment import Building, Site
    from missions.geo import GeodeticOrigin

    rng = np.random.default_rng(seed)
    buildings = []
    for k in range(n_buildings):
        cx, cy = rng.uniform(-150, 150, size=2)
        w, h = rng.uniform(8, 40, size=2)
        angle = rng.uniform(0, np.pi)
        c, s = np.cos(angle), np.sin(angle)
        box = np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]])
        buildings.append(Building(id=f"B{k}", height_m=float(rng.uniform(40, 80)),
                                  footprint_enu_m=box @ np.array([[c, s], [-s, c]]) + [cx, cy]))
    base = Site(id="BASE", east_m=-190.0, north_m=-190.0, alt_m=0.0)
    env = Environment(name=f"random{seed}", source="random", origin=GeodeticOrigin(
        lat_deg=0.0, lon_deg=0.0, alt_amsl_m=0.0), area_enu_m=(-200.0, 200.0, -200.0, 200.0),
        cruise_alt_m=30.0, obstacle_margin_m=5.0, vertical_clearance_m=5.0, base=base,
        buildings=tuple(buildings), waypoints=(), trajectories={})
    points = rng.uniform(-180, 180, size=(4 * n_waypoints, 2))
    free = points[~env.blocked_points(points)][:n_waypoints]
    waypoints = tuple(Site(id=f"W{k}", east_m=float(e), north_m=float(n),
                           alt_m=float(rng.uniform(25, 35))) for k, (e, n) in enumerate(free))
    return Environment(name=env.name, source=env.source, origin=env.origin,
                       area_enu_m=env.area_enu_m, cruise_alt_m=env.cruise_alt_m,
                       obstacle_margin_m=env.obstacle_margin_m,
                       vertical_clearance_m=env.vertical_clearance_m, base=base,
                       buildings=env.buildings, waypoints=waypoints, trajectories={})


def free_points(env: Environment, count: int, seed: int, alt_m: float = 30.0
                ) -> NDArray[np.float64]:
    """``count`` random points (x, y, alt) in the environment's area, outside every obstacle."""
    rng = np.random.default_rng(seed)
    e0, e1, n0, n1 = env.area_enu_m
    xy = np.column_stack([rng.uniform(e0, e1, 8 * count), rng.uniform(n0, n1, 8 * count)])
    xy = xy[~env.blocked_points(xy)][:count]
    return np.column_stack([xy, np.full(len(xy), alt_m)])
