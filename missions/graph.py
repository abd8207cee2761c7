"""The obstacle-aware resource graph: shortest obstacle-free paths between nodes and their costs.

Paths come from the environment's visibility graph (``missions.visibility``) plus the request's
own points. Path geometry is the shortest by distance, which wind does not change; the resources
along it (time, energy) are directed, because wind makes r_ij != r_ji. Altitude varies linearly
with distance along a leg between two waypoints; a leg into the base (a ground node) is flown as
NAV_LAND is, at the start's altitude and then straight down, and a leg out of it as NAV_TAKEOFF
is, straight up and then at the destination's altitude, so the costs carry the whole climb and
descent the vehicle flies.

Only what touches the request's own points is computed per build: their segments to the
environment's vertices and one Dijkstra from each. Leg costs between nodes at one altitude are
sums over visibility edges, each edge costed once per build.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from missions.environment import Environment
from missions.geometry import points_inside
from missions.performance import FlightCondition, PerformanceParams, segment_resources
from missions.shortest_paths import NO_VERTEX, shortest_paths
from missions.visibility import (
    STATIC_CACHE_MAX, VERTEX_CLEARANCE_M, StaticGraph, blocked_segments, clear_static_cache,
    static_cache_len, static_graph, xy_key,
)

__all__ = [
    "STATIC_CACHE_MAX", "VERTEX_CLEARANCE_M", "LegResources", "Paths", "UnreachableError",
    "build_paths", "clear_static_cache", "ground_nodes", "leg_resources", "static_cache_len",
]

class UnreachableError(ValueError):
    """A node lies inside an inflated obstacle, or no obstacle-free path joins two nodes."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Paths:
    """Shortest obstacle-free paths between every ordered pair of nodes.

    Node i sits at vertex ``node_vertex[i]`` of ``vertices_2d``; ``predecessors[i, v]`` is the
    vertex before v on the shortest path from node i, ``vertex_dist_m[i, v]`` its length.
    ``path(i, j)`` is the (k, 3) polyline from
    node i to node j including both ends; ``ground`` marks the nodes the vehicle lands at and
    takes off from (the base).
    """

    node_ids: tuple[str, ...]
    positions_enu_m: NDArray[np.float64]
    vertices_2d: NDArray[np.float64]
    node_vertex: NDArray[np.int64]
    predecessors: NDArray[np.int32]
    vertex_dist_m: NDArray[np.float64]
    horizontal_m: NDArray[np.float64]
    ground: NDArray[np.bool_]
    # The environment's site-to-site paths as edge lists (missions.visibility.StaticGraph), so a
    # build costs their edges once instead of walking each path; None: walk every path.
    static: StaticGraph | None = None

    def path(self, i: int, j: int) -> NDArray[np.float64]:
        chain = self._chain(i, j)
        xy = self.vertices_2d[chain]
        seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
        frac = np.concatenate([[0.0], np.cumsum(seg)]) / max(seg.sum(), 1e-12)
        pos, ground = self.positions_enu_m, self.ground
        z = _flight_altitude(frac[None, :], pos[[i], 2], pos[[j], 2], ground[[j]],
                             ground[[i]] & ~ground[[j]])[0]
        # The ground node itself keeps its own altitude: the polyline ends (or starts) on it.
        z[0], z[-1] = pos[i, 2], pos[j, 2]
        return np.column_stack([xy, z])

    def segments(self, src: NDArray[np.int64] | None = None, dst: NDArray[np.int64] | None = None
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
        """The straight segments (starts, ends, pair i*n+j) of the paths src[k]->dst[k] (every
        ordered pair by default), pair-major, each path's in flying order; a ground leg's
        vertical part is its own segment at the ground node."""
        if src is None or dst is None:
            src, dst = np.nonzero(~np.eye(len(self.node_ids), dtype=bool))
        return _pair_segments(self, np.asarray(src, dtype=np.int64),
                              np.asarray(dst, dtype=np.int64))

    def _chain(self, i: int, j: int) -> list[int]:
        source = int(self.node_vertex[i])
        chain = [int(self.node_vertex[j])]
        while chain[-1] != source:
            prev = int(self.predecessors[i, chain[-1]])
            if prev < 0:
                raise UnreachableError(f"no path from {self.node_ids[i]} to {self.node_ids[j]}")
            chain.append(prev)
        chain.reverse()
        return chain


def _flight_altitude(frac: NDArray[np.float64], z0: NDArray[np.float64], z1: NDArray[np.float64],
                     into_ground: NDArray[np.bool_], out_of_ground: NDArray[np.bool_]
                     ) -> NDArray[np.float64]:
    """Altitude at each fraction of a leg's length (rows: legs) before its ground part: the start's
    on the way to land, the destination's after a take-off, linear between two waypoints."""
    linear = z0[:, None] + frac * (z1 - z0)[:, None]
    return np.where(into_ground[:, None], z0[:, None],
                    np.where(out_of_ground[:, None], z1[:, None], linear))


def _back_chains(paths: Paths, src: NDArray[np.int64], dst: NDArray[np.int64]
                 ) -> NDArray[np.int64]:
    """Each path's vertices from its end back to its start, padded with the start: (pairs, L)."""
    source = paths.node_vertex[src]
    cur = paths.node_vertex[dst]
    steps = [cur]
    while True:
        active = cur != source
        if not active.any():
            break
        prev = np.where(active, paths.predecessors[src, cur], cur)
        if (prev < 0).any():
            bad = int(np.flatnonzero(prev < 0)[0])
            raise UnreachableError(f"no path from {paths.node_ids[src[bad]]} to "
                                   f"{paths.node_ids[dst[bad]]}")
        steps.append(prev)
        cur = prev
    return np.stack(steps, axis=1)


def _pair_segments(paths: Paths, src: NDArray[np.int64], dst: NDArray[np.int64]
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """The same arithmetic as ``Paths.path`` per pair, done for all pairs of a length at once,
    plus the vertical segment at the ground end of a landing or take-off leg."""
    n = len(paths.node_ids)
    if not len(src):
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    pos, ground, vertices_2d = paths.positions_enu_m, paths.ground, paths.vertices_2d
    back = _back_chains(paths, src, dst)  # end, ..., start, then start repeated
    n_points = 1 + (back != paths.node_vertex[src][:, None]).sum(axis=1)
    into_ground = ground[dst]
    out_of_ground = ground[src] & ~into_ground
    vertical = into_ground | out_of_ground
    n_segs = n_points - 1 + vertical
    first = np.concatenate([[0], np.cumsum(n_segs)[:-1]])
    total = int(n_segs.sum())
    starts = np.empty((total, 3))
    ends = np.empty((total, 3))
    for length in np.flatnonzero(np.bincount(n_points)):  # the lengths there are, ascending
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
    owner = np.repeat(src * n + dst, n_segs)
    return starts, ends, owner


def _node_vertices(static: StaticGraph, node_ids: Sequence[str], pos: NDArray[np.float64]
                   ) -> tuple[NDArray[np.int64], list[int]]:
    """Each node's vertex: a site of the environment is its own static vertex; every other point
    (a hover point) gets a new vertex after the static ones. Also the nodes that are new."""
    by_id = {sid: v for v, sid in enumerate(static.site_ids)}
    node_vertex = np.empty(len(node_ids), dtype=np.int64)
    extras: list[int] = []
    for i, nid in enumerate(node_ids):
        v = by_id.get(nid)
        if v is not None and np.array_equal(static.vertices[v], pos[i, :2]):
            node_vertex[i] = v
        else:
            node_vertex[i] = len(static.vertices) + len(extras)
            extras.append(i)
    return node_vertex, extras


def _extra_edges(static: StaticGraph, points: NDArray[np.float64]
                 ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """The unblocked segments from new points (vertices k, k+1, ...) to every static vertex and to
    each other, each tested from its lower-numbered end (a point over a site reuses its tests)."""
    k, n_sites = len(static.vertices), static.n_sites
    rows, cols, lengths = [], [], []
    for e, xy in enumerate(points):
        over_site = static.site_index.get(xy_key(xy))
        if over_site is not None:
            blocked = static.blocked[over_site].copy()
            blocked[over_site] = False
        else:
            a = np.repeat(xy[None], k, axis=0)
            sites, corners = static.vertices[:n_sites], static.vertices[n_sites:]
            blocked = np.concatenate([
                blocked_segments(sites, a[:n_sites], static.obstacles),
                blocked_segments(a[n_sites:], corners, static.obstacles)])
        others = points[:e]
        if len(others):
            blocked = np.concatenate([blocked, blocked_segments(
                others, np.repeat(xy[None], len(others), axis=0), static.obstacles)])
        targets = np.flatnonzero(~blocked)
        ends = np.concatenate([static.vertices, others])[targets]
        rows.append(np.full(len(targets), k + e))
        cols.append(targets)
        lengths.append(np.maximum(np.linalg.norm(ends - xy, axis=1), 1e-9))
    if not rows:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0)
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(lengths)


def _first_hops(pred: NDArray[np.int32], source: int) -> NDArray[np.int64]:
    """For every vertex v, the vertex after ``source`` on the shortest path source -> v."""
    hop = np.arange(len(pred), dtype=np.int64)
    while True:
        prev = pred[hop].astype(np.int64)
        step = (prev != source) & (prev >= 0)
        if not step.any():
            return hop
        hop = np.where(step, prev, hop)


def build_paths(env: Environment, node_ids: tuple[str, ...],
                positions_enu_m: NDArray[np.float64]) -> Paths:
    """Shortest obstacle-free paths between all ordered pairs of the given nodes.

    The environment's own sites take their paths from its static graph (cached per process);
    each other point is joined to the graph and searched from once.
    """
    pos = np.asarray(positions_enu_m, dtype=np.float64)
    static = static_graph(env)
    inside = np.zeros(len(pos), dtype=bool)
    for poly in static.obstacles:
        inside |= points_inside(pos[:, :2], poly)
    if inside.any():
        bad = [node_ids[i] for i in np.flatnonzero(inside)]
        raise UnreachableError(f"nodes inside an inflated obstacle: {', '.join(bad)}")
    node_vertex, extras = _node_vertices(static, node_ids, pos)
    k_static = len(static.vertices)
    vertices = np.concatenate([static.vertices, pos[extras, :2]])
    k = len(vertices)
    n = len(pos)
    dist_rows = np.full((n, k), np.inf)
    pred_rows = np.full((n, k), NO_VERTEX, dtype=np.int32)
    sites = np.flatnonzero(node_vertex < k_static)
    dist_rows[sites, :k_static] = static.site_dist_m[node_vertex[sites]]
    pred_rows[sites, :k_static] = static.site_pred[node_vertex[sites]]
    if extras:
        er, ec, ew = _extra_edges(static, pos[extras, :2])
        rows = np.concatenate([static.edge_rows, er, ec])
        cols = np.concatenate([static.edge_cols, ec, er])
        weights = np.concatenate([static.edge_m, ew, ew])
        sources = k_static + np.arange(len(extras))
        dist, pred = shortest_paths(k, rows, cols, weights, sources)
        dist_rows[extras] = dist
        pred_rows[extras] = pred
        for e, v in enumerate(sources):
            # Into a new point: the reverse of the search from it, so the last hop before it
            # is the first hop out of it, and the rest is the site's own shortest path.
            dist_rows[sites, v] = dist[e, node_vertex[sites]]
            hops = _first_hops(pred[e], int(v))[node_vertex[sites]]
            pred_rows[sites, v] = np.where(np.isfinite(dist[e, node_vertex[sites]]), hops,
                                           NO_VERTEX)
    horizontal = dist_rows[:, node_vertex]
    np.fill_diagonal(horizontal, 0.0)
    if not np.all(np.isfinite(horizontal)):
        i, j = np.argwhere(~np.isfinite(horizontal))[0]
        raise UnreachableError(f"no obstacle-free path from {node_ids[i]} to {node_ids[j]}")
    for a in (pos, vertices, node_vertex, pred_rows, dist_rows, horizontal):
        a.setflags(write=False)
    return Paths(node_ids=tuple(node_ids), positions_enu_m=pos, vertices_2d=vertices,
                 node_vertex=node_vertex, predecessors=pred_rows, vertex_dist_m=dist_rows,
                 horizontal_m=horizontal, ground=ground_nodes(env, node_ids), static=static)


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


def _edge_costs(paths: Paths, keys: NDArray[np.int64], params: PerformanceParams,
                condition: FlightCondition) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Level-flight (distance, time, energy) of each distinct visibility edge p*k+q among
    ``keys``, as columns of one array, and each key's row in it."""
    k = len(paths.vertices_2d)
    used = np.zeros(k * k, dtype=bool)
    used[keys] = True
    edges = np.flatnonzero(used)
    index = np.zeros(k * k, dtype=np.int64)
    index[edges] = np.arange(len(edges))
    zero = np.zeros((len(edges), 1))
    a = np.hstack([paths.vertices_2d[edges // k], zero])
    b = np.hstack([paths.vertices_2d[edges % k], zero])
    return np.column_stack(segment_resources(a, b, params, condition)), index[keys]


def _chain_sums(paths: Paths, src: NDArray[np.int64], dst: NDArray[np.int64],
                params: PerformanceParams, condition: FlightCondition) -> NDArray[np.float64]:
    """Resources (pairs, 3) of level paths, walking each: its edges added in flying order."""
    back = _back_chains(paths, src, dst)
    k = len(paths.vertices_2d)
    prev, cur = back[:, 1:], back[:, :-1]
    live = prev != cur
    keys = prev * k + cur
    costs, at = _edge_costs(paths, keys[live], params, condition)
    edge_at = np.zeros(keys.shape, dtype=np.int64)
    edge_at[live] = at
    sums = np.zeros((len(src), 3))
    for step in range(back.shape[1] - 2, -1, -1):  # the first edge flown is the last found
        rows = np.flatnonzero(live[:, step])
        sums[rows] += costs[edge_at[rows, step]]
    return sums


def _level_sums(paths: Paths, src: NDArray[np.int64], dst: NDArray[np.int64],
                params: PerformanceParams, condition: FlightCondition) -> NDArray[np.float64]:
    """Resources (pairs, 3) of the paths src -> dst flown at one altitude: between two sites
    from the environment's path-edge matrix, the rest by walking them; the same additions in the
    same order either way."""
    sums = np.zeros((len(src), 3))
    static = paths.static
    vs, vd = paths.node_vertex[src], paths.node_vertex[dst]
    between_sites = ((vs < static.n_sites) & (vd < static.n_sites) if static is not None
                     else np.zeros(len(src), dtype=bool))
    if static is not None and between_sites.any():
        a, b = (static.vertices[static.path_edges[:, c]] for c in (0, 1))
        zero = np.zeros((len(a), 1))
        costs = np.column_stack(segment_resources(np.hstack([a, zero]), np.hstack([b, zero]),
                                                  params, condition))
        every_pair = static.site_paths.sums(costs)  # cheaper than picking rows out of it
        sums[between_sites] = every_pair[vs[between_sites] * static.n_sites + vd[between_sites]]
    rest = ~between_sites
    if rest.any():
        sums[rest] = _chain_sums(paths, src[rest], dst[rest], params, condition)
    return sums


def leg_resources(paths: Paths, params: PerformanceParams, condition: FlightCondition
                  ) -> LegResources:
    """Resources of flying every path i->j under a flight condition (vectorised)."""
    n = len(paths.node_ids)
    src, dst = np.nonzero(~np.eye(n, dtype=bool))
    z, ground = paths.positions_enu_m[:, 2], paths.ground
    level = ~ground[src] & ~ground[dst] & (z[src] == z[dst])
    out = [np.zeros(n * n) for _ in range(3)]
    sums = _level_sums(paths, src[level], dst[level], params, condition)
    for column, total in enumerate(out):
        total[src[level] * n + dst[level]] = sums[:, column]
    starts, ends, owner = paths.segments(src[~level], dst[~level])
    for total, part in zip(out, segment_resources(starts, ends, params, condition), strict=True):
        total += np.bincount(owner, weights=part, minlength=n * n)
    return LegResources(distance_m=out[0].reshape(n, n), time_s=out[1].reshape(n, n),
                        energy_wh=out[2].reshape(n, n))
