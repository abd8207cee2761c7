"""The obstacle-aware resource graph: shortest obstacle-free paths between nodes and their costs.

Paths come from a visibility graph over the inflated obstacle polygons (vertices pushed out by a
few centimetres so a path may run along an inflated edge without entering it). Path geometry is
the shortest by distance, which wind does not change; the resources along it (time, energy) are
directed, because wind makes r_ij != r_ji. Altitude varies linearly with distance along a leg
between two waypoints; a leg into the base (a ground node) is flown as NAV_LAND is, at the start's
altitude and then straight down, and a leg out of it as NAV_TAKEOFF is, straight up and then at the
destination's altitude, so the costs carry the whole climb and descent the vehicle flies.

Every replan in one environment shares the obstacles, the corners and the blocked tests between
the environment's own sites and corners; these are kept in a small per-process cache keyed by a
digest of the environment's content (so an edited environment is never served stale data), and
only the segments touching other points (the hover point) are tested per build.
"""

from __future__ import annotations

import hashlib
import os
import threading
from collections import OrderedDict
from collections.abc import Sequence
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

    ``path(i, j)`` is a (k, 3) polyline from node i to node j including both ends; ``ground``
    marks the nodes the vehicle lands at and takes off from (the base). The segments, pair-major
    in flying order, are what the costs are summed over: a ground leg's vertical part is its own
    segment at the ground node.
    """

    node_ids: tuple[str, ...]
    positions_enu_m: NDArray[np.float64]
    vertices_2d: NDArray[np.float64]
    predecessors: NDArray[np.int32]
    horizontal_m: NDArray[np.float64]
    segment_start_m: NDArray[np.float64]
    segment_end_m: NDArray[np.float64]
    segment_pair: NDArray[np.int64]
    ground: NDArray[np.bool_]

    def path(self, i: int, j: int) -> NDArray[np.float64]:
        return _path(self.vertices_2d, self.predecessors, self.positions_enu_m, self.node_ids, i, j,
                     ground=self.ground)


def _flight_altitude(frac: NDArray[np.float64], z0: NDArray[np.float64], z1: NDArray[np.float64],
                     into_ground: NDArray[np.bool_], out_of_ground: NDArray[np.bool_]
                     ) -> NDArray[np.float64]:
    """Altitude at each fraction of a leg's length (rows: legs) before its ground part: the start's
    on the way to land, the destination's after a take-off, linear between two waypoints."""
    linear = z0[:, None] + frac * (z1 - z0)[:, None]
    return np.where(into_ground[:, None], z0[:, None],
                    np.where(out_of_ground[:, None], z1[:, None], linear))


def _path(vertices_2d: NDArray[np.float64], predecessors: NDArray[np.int32],
          positions_enu_m: NDArray[np.float64], node_ids: tuple[str, ...], i: int, j: int,
          *, ground: NDArray[np.bool_]) -> NDArray[np.float64]:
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
        z = _flight_altitude(frac[None, :], positions_enu_m[[i], 2], positions_enu_m[[j], 2],
                             ground[[j]], ground[[i]] & ~ground[[j]])[0]
        # The ground node itself keeps its own altitude: the polyline ends (or starts) on it.
        z[0], z[-1] = positions_enu_m[i, 2], positions_enu_m[j, 2]
        return np.column_stack([xy, z])


def _blocked_segments(a: NDArray[np.float64], b: NDArray[np.float64],
                      polygons: Sequence[NDArray[np.float64]]) -> NDArray[np.bool_]:
    """Which segments a->b (each (k, 2)) enter some polygon's interior."""
    blocked = np.zeros(len(a), dtype=bool)
    for poly in polygons:
        # A cheap bounding-box reject first: most segment/polygon pairs are far apart.
        lo, hi = poly.min(axis=0), poly.max(axis=0)
        near = ~((np.maximum(a, b) < lo).any(axis=1) | (np.minimum(a, b) > hi).any(axis=1))
        near &= ~blocked
        if near.any():
            blocked[near] |= segments_blocked(a[near], b[near], poly)
    return blocked


def _visibility_edges(points: NDArray[np.float64], polygons: Sequence[NDArray[np.float64]],
                      static: _StaticGraph | None = None,
                      static_index: NDArray[np.int64] | None = None) -> NDArray[np.float64]:
    """Symmetric k x k weights of the unblocked straight segments between points (0: no edge).

    Pairs whose both ends are vertices of ``static`` (``static_index`` >= 0) take their blocked
    flag from its table; the others are tested against the polygons.
    """
    k = len(points)
    ii, jj = np.triu_indices(k, 1)
    a, b = points[ii], points[jj]
    if static is None or static_index is None:
        blocked = _blocked_segments(a, b, polygons)
    else:
        si, sj = static_index[ii], static_index[jj]
        known = (si >= 0) & (sj >= 0)
        blocked = np.zeros(len(ii), dtype=bool)
        blocked[known] = static.blocked[si[known], sj[known]]
        fresh = ~known
        if fresh.any():
            blocked[fresh] = _blocked_segments(a[fresh], b[fresh], polygons)
    w = np.full((k, k), 0.0)
    length = np.linalg.norm(b - a, axis=1)
    ok = ~blocked
    w[ii[ok], jj[ok]] = np.maximum(length[ok], 1e-9)
    w[jj[ok], ii[ok]] = np.maximum(length[ok], 1e-9)
    return w


@dataclass(frozen=True, slots=True, kw_only=True)
class _StaticGraph:
    """What every request in one environment shares: the obstacles, the usable corners, and
    which straight segments between the environment's sites and corners are blocked.

    Vertices are the sites (base, then the waypoints) followed by the corners; ``blocked[p, q]``
    is the test of the segment from vertex p to vertex q (both directions are stored, so a
    request sees exactly the floating-point test it would have made itself).
    """

    obstacles: tuple[NDArray[np.float64], ...]
    corners: NDArray[np.float64]
    n_sites: int
    site_index: dict[bytes, int]
    blocked: NDArray[np.bool_]


STATIC_CACHE_MAX = 8
_static_cache: OrderedDict[bytes, _StaticGraph] = OrderedDict()
_static_lock = threading.Lock()


def _new_lock_in_child() -> None:
    # A process forked while another thread held the lock must not inherit it held.
    global _static_lock
    _static_lock = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_new_lock_in_child)


def _environment_key(env: Environment) -> bytes:
    """A digest of everything the static graph depends on (content, not identity: never stale)."""
    h = hashlib.blake2b(digest_size=20)
    h.update(np.array([env.obstacle_margin_m, env.vertical_clearance_m, env.cruise_alt_m,
                       VERTEX_CLEARANCE_M], dtype=np.float64).tobytes())
    for bld in env.buildings:
        fp = np.ascontiguousarray(bld.footprint_enu_m, dtype=np.float64)
        h.update(np.array([bld.height_m, *fp.shape], dtype=np.float64).tobytes())
        h.update(fp.tobytes())
    sites = [env.base, *env.waypoints]
    h.update(np.array([[s.east_m, s.north_m, s.alt_m] for s in sites], dtype=np.float64).tobytes())
    return h.digest()


def _xy_key(xy: NDArray[np.float64]) -> bytes:
    return np.ascontiguousarray(xy, dtype=np.float64).tobytes()


def _make_static_graph(env: Environment) -> _StaticGraph:
    obstacles = env.inflated_obstacles()
    corners = env.inflated_obstacles(extra_m=VERTEX_CLEARANCE_M)
    corner_pts = np.concatenate(corners) if corners else np.zeros((0, 2))
    if len(corner_pts):
        # Corners that fall inside a neighbouring obstacle are unusable.
        inside = np.zeros(len(corner_pts), dtype=bool)
        for poly in obstacles:
            inside |= points_inside(corner_pts, poly)
        corner_pts = corner_pts[~inside]
    sites = np.array([[s.east_m, s.north_m] for s in (env.base, *env.waypoints)],
                     dtype=np.float64)
    vertices = np.concatenate([sites, corner_pts])
    k = len(vertices)
    pp, qq = np.nonzero(~np.eye(k, dtype=bool))
    blocked = np.zeros((k, k), dtype=bool)
    blocked[pp, qq] = _blocked_segments(vertices[pp], vertices[qq], obstacles)
    blocked.setflags(write=False)
    corner_pts.setflags(write=False)
    site_index: dict[bytes, int] = {}
    for idx, xy in enumerate(sites):
        site_index.setdefault(_xy_key(xy), idx)
    return _StaticGraph(obstacles=tuple(obstacles), corners=corner_pts, n_sites=len(sites),
                        site_index=site_index, blocked=blocked)


def _static_graph(env: Environment) -> _StaticGraph:
    """The environment's static graph from a small per-process LRU cache keyed by content."""
    key = _environment_key(env)
    with _static_lock:
        hit = _static_cache.get(key)
        if hit is not None:
            _static_cache.move_to_end(key)
            return hit
    made = _make_static_graph(env)
    with _static_lock:
        _static_cache[key] = made
        _static_cache.move_to_end(key)
        while len(_static_cache) > STATIC_CACHE_MAX:
            _static_cache.popitem(last=False)
    return made


def clear_static_cache() -> None:
    """Forget every cached environment graph (the next build of each recomputes it)."""
    with _static_lock:
        _static_cache.clear()


def static_cache_len() -> int:
    """How many environments' static graphs this process holds (at most STATIC_CACHE_MAX)."""
    with _static_lock:
        return len(_static_cache)


def _pair_segments(vertices_2d: NDArray[np.float64], predecessors: NDArray[np.int32],
                   pos: NDArray[np.float64], node_ids: tuple[str, ...], ground: NDArray[np.bool_]
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """The segments of every path i->j (i != j), pair-major in (i, j) order, each path's in
    flying order: the same arithmetic as ``_path`` per pair, done for all pairs of a length at
    once, plus the vertical segment at the ground end of a landing or take-off leg."""
    n = len(pos)
    src, dst = np.nonzero(~np.eye(n, dtype=bool))
    if not len(src):
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    steps = [dst]
    cur = dst
    while True:
        active = cur != src
        if not active.any():
            break
        prev = np.where(active, predecessors[src, cur], cur)
        if (prev < 0).any():
            bad = int(np.flatnonzero(prev < 0)[0])
            raise UnreachableError(f"no path from {node_ids[src[bad]]} to {node_ids[dst[bad]]}")
        steps.append(prev)
        cur = prev
    back = np.stack(steps, axis=1)  # j, ..., i, then i repeated
    n_points = 1 + (back != src[:, None]).sum(axis=1)
    into_ground = ground[dst]
    out_of_ground = ground[src] & ~into_ground
    vertical = into_ground | out_of_ground
    n_segs = n_points - 1 + vertical
    first = np.concatenate([[0], np.cumsum(n_segs)[:-1]])
    total = int(n_segs.sum())
    starts = np.empty((total, 3))
    ends = np.empty((total, 3))
    for length in np.unique(n_points):
        for kind in (~vertical, into_ground, out_of_ground):
            rows = np.flatnonzero((n_points == length) & kind)
            if not len(rows):
                continue
            chain = back[rows, :length][:, ::-1]
            xy = vertices_2d[chain]
            seg = np.linalg.norm(np.diff(xy, axis=1), axis=2)
            frac = np.concatenate([np.zeros((len(rows), 1)), np.cumsum(seg, axis=1)], axis=1)
            frac /= np.maximum(seg.sum(axis=1), 1e-12)[:, None]
            z0, z1 = pos[src[rows], 2], pos[dst[rows], 2]
            z = _flight_altitude(frac, z0, z1, into_ground[rows], out_of_ground[rows])
            pts = np.concatenate([xy, z[..., None]], axis=2)
            if kind is into_ground:
                down = np.concatenate([xy[:, -1], z1[:, None]], axis=1)
                pts = np.concatenate([pts, down[:, None]], axis=1)
            elif kind is out_of_ground:
                up = np.concatenate([xy[:, 0], z0[:, None]], axis=1)
                pts = np.concatenate([up[:, None], pts], axis=1)
            k = pts.shape[1] - 1
            at = (first[rows][:, None] + np.arange(k)).ravel()
            starts[at] = pts[:, :-1].reshape(-1, 3)
            ends[at] = pts[:, 1:].reshape(-1, 3)
    owner = np.repeat(src.astype(np.int64) * n + dst, n_segs)
    return starts, ends, owner


def build_paths(env: Environment, node_ids: tuple[str, ...],
                positions_enu_m: NDArray[np.float64]) -> Paths:
    """Shortest obstacle-free paths between all ordered pairs of the given nodes.

    The obstacles, corners and the blocked tests between the environment's own sites and corners
    come from a per-process cache keyed by the environment's content; only segments touching
    other points (a hover point) are tested per call. Dijkstra runs on the same graph as an
    uncached build, so the paths are the same.
    """
    pos = np.asarray(positions_enu_m, dtype=np.float64)
    static = _static_graph(env)
    blocked = np.zeros(len(pos), dtype=bool)
    for poly in static.obstacles:
        blocked |= points_inside(pos[:, :2], poly)
    if blocked.any():
        bad = [node_ids[i] for i in np.flatnonzero(blocked)]
        raise UnreachableError(f"nodes inside an inflated obstacle: {', '.join(bad)}")
    vertices = np.concatenate([pos[:, :2], static.corners])
    node_index = [static.site_index.get(_xy_key(xy), -1) for xy in pos[:, :2]]
    static_index = np.concatenate([np.array(node_index, dtype=np.int64),
                                   static.n_sites + np.arange(len(static.corners))])
    weights = _visibility_edges(vertices, static.obstacles, static, static_index)
    dist, pred = shortest_path(csr_matrix(weights), method="D", directed=False,
                               return_predecessors=True, indices=np.arange(len(pos)))
    n = len(pos)
    horizontal = dist[:, :n]
    if not np.all(np.isfinite(horizontal)):
        i, j = np.argwhere(~np.isfinite(horizontal))[0]
        raise UnreachableError(f"no obstacle-free path from {node_ids[i]} to {node_ids[j]}")
    pred = pred.astype(np.int32)
    ground = ground_nodes(env, node_ids)
    starts, ends, owner = _pair_segments(vertices, pred, pos, tuple(node_ids), ground)
    return Paths(node_ids=tuple(node_ids), positions_enu_m=pos, vertices_2d=vertices,
                 predecessors=pred, horizontal_m=horizontal, segment_start_m=starts,
                 segment_end_m=ends, segment_pair=owner, ground=ground)


def ground_nodes(env: Environment, node_ids: Sequence[str]) -> NDArray[np.bool_]:
    """Which nodes are the base, where plans land (NAV_LAND) and missions take off."""
    marks = np.array([nid == env.base.id for nid in node_ids], dtype=bool)
    marks.setflags(write=False)
    return marks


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
