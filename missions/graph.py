"""The obstacle-aware resource graph: shortest obstacle-free paths between nodes and their costs.

Paths come from a visibility graph over the inflated obstacle polygons (vertices pushed out by a
few centimetres so a path may run along an inflated edge without entering it). Path geometry is
the shortest by distance, which wind does not change; the resources along it (time, energy) are
directed, because wind makes r_ij != r_ji. Altitude varies linearly with distance along a leg.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from missions.environment import Environment
from missions.geometry import points_inside, segments_blocked
from missions.performance import FlightCondition, PerformanceParams, segment_resources

VERTEX_CLEARANCE_M = 0.05


class UnreachableError(ValueError):
    """A node lies inside an inflated obstacle, or no obstacle-free path joins two nodes."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Paths:
    """Shortest obstacle-free paths between every ordered pair of nodes.

    ``path(i, j)`` is a (k, 3) polyline from node i to node j including both ends.
    """

    node_ids: tuple[str, ...]
    positions_enu_m: NDArray[np.float64]
    vertices_2d: NDArray[np.float64]
    predecessors: NDArray[np.int32]
    horizontal_m: NDArray[np.float64]
    segment_start_m: NDArray[np.float64]
    segment_end_m: NDArray[np.float64]
    segment_pair: NDArray[np.int64]

    def path(self, i: int, j: int) -> NDArray[np.float64]:
        return _path(self.vertices_2d, self.predecessors, self.positions_enu_m, self.node_ids, i, j)


def _path(vertices_2d: NDArray[np.float64], predecessors: NDArray[np.int32],
          positions_enu_m: NDArray[np.float64], node_ids: tuple[str, ...], i: int, j: int
          ) -> NDArray[np.float64]:
        chain = [j]
        while chain[-1] != i:
            prev = int(predecessors[i, chain[-1]])
            if prev < 0:
                raise UnreachableError(f"no path from {node_ids[i]} to {node_ids[j]}")
            chain.append(prev)
        chain.reverse()
        xy = vertices_2d[chain]
        seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
        frac = np.concatenate([[0.0], np.cumsum(seg)]) / max(seg.sum(), 1e-12)
        z0, z1 = positions_enu_m[i, 2], positions_enu_m[j, 2]
        return np.column_stack([xy, z0 + frac * (z1 - z0)])


def _visibility_edges(points: NDArray[np.float64], polygons: list[NDArray[np.float64]]
                      ) -> NDArray[np.float64]:
    k = len(points)
    ii, jj = np.triu_indices(k, 1)
    a, b = points[ii], points[jj]
    blocked = np.zeros(len(ii), dtype=bool)
    for poly in polygons:
        # A cheap bounding-box reject first: most segment/polygon pairs are far apart.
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


def build_paths(env: Environment, node_ids: tuple[str, ...],
                positions_enu_m: NDArray[np.float64]) -> Paths:
    """Shortest obstacle-free paths between all ordered pairs of the given nodes."""
    pos = np.asarray(positions_enu_m, dtype=np.float64)
    blocked = env.blocked_points(pos)
    if blocked.any():
        bad = [node_ids[i] for i in np.flatnonzero(blocked)]
        raise UnreachableError(f"nodes inside an inflated obstacle: {', '.join(bad)}")
    obstacles = env.inflated_obstacles()
    corners = env.inflated_obstacles(extra_m=VERTEX_CLEARANCE_M)
    corner_pts = np.concatenate(corners) if corners else np.zeros((0, 2))
    if len(corner_pts):
        # Corners that fall inside a neighbouring obstacle are unusable.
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
    pred = pred.astype(np.int32)
    starts, ends, owner = [], [], []
    for i in range(n):
        for j in range(n):
            if i != j:
                pts = _path(vertices, pred, pos, tuple(node_ids), i, j)
                starts.append(pts[:-1])
                ends.append(pts[1:])
                owner.append(np.full(len(pts) - 1, i * n + j, dtype=np.int64))
    empty = np.zeros((0, 3))
    return Paths(node_ids=tuple(node_ids), positions_enu_m=pos, vertices_2d=vertices,
                 predecessors=pred, horizontal_m=horizontal,
                 segment_start_m=np.concatenate(starts) if starts else empty,
                 segment_end_m=np.concatenate(ends) if ends else empty,
                 segment_pair=np.concatenate(owner) if owner else np.zeros(0, dtype=np.int64))


@dataclass(frozen=True, slots=True, kw_only=True)
class LegResources:
    """Directed n x n resources of the travel between nodes (no dwell)."""

    distance_m: NDArray[np.float64]
    time_s: NDArray[np.float64]
    energy_wh: NDArray[np.float64]


def leg_resources(paths: Paths, params: PerformanceParams, condition: FlightCondition
                  ) -> LegResources:
    """Resources of flying every path i->j under a flight condition (vectorised over segments)."""
    n = len(paths.node_ids)
    sd, st, se = segment_resources(paths.segment_start_m, paths.segment_end_m, params, condition)
    d = np.bincount(paths.segment_pair, weights=sd, minlength=n * n)
    t = np.bincount(paths.segment_pair, weights=st, minlength=n * n)
    e = np.bincount(paths.segment_pair, weights=se, minlength=n * n)
    return LegResources(distance_m=d.reshape(n, n), time_s=t.reshape(n, n),
                        energy_wh=e.reshape(n, n))
