"""The visibility graph every request in one environment shares, built once per process.

Vertices are the environment's sites (base, then the waypoints) followed by the usable corners of
the inflated obstacles (pushed out by a few centimetres so a path may run along an inflated edge
without entering it). The graph holds which straight segments between them are blocked, the
unblocked ones as weighted edges, and the shortest paths from every site over it. A request adds
only its own points (a hover point): sites are free points, so a path between two sites never
gets shorter through one of them, and the shortest paths between sites are the environment's.

The graphs live in a small per-process cache keyed by a digest of the environment's content, so
an edited environment is never served stale data.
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

from missions.environment import Environment
from missions.geometry import points_inside, segments_blocked
from missions.shortest_paths import shortest_paths

VERTEX_CLEARANCE_M = 0.05
STATIC_CACHE_MAX = 8


def blocked_segments(a: NDArray[np.float64], b: NDArray[np.float64],
                     polygons: Sequence[NDArray[np.float64]]) -> NDArray[np.bool_]:
    """Which segments a->b (each (k, 2)) enter some polygon's interior.

    Each polygon runs the exact test only on the segments not yet known blocked that come near
    it: their bounding box meets the polygon's, and their line passes within the polygon's
    circumradius of its centre. The open list shrinks as polygons block segments, so a city of
    long segments costs little more than a block of short ones.
    """
    blocked = np.zeros(len(a), dtype=bool)
    open_idx = np.arange(len(a))
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    unit = np.where(length > 0, length, 1.0)
    # The line's unit normal and offset; a degenerate segment gets a zero normal (never filtered).
    nx, ny = -d[:, 1] / unit, d[:, 0] / unit
    cols = [lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1], nx, ny, nx * a[:, 0] + ny * a[:, 1]]
    lo_x, lo_y, hi_x, hi_y, nx, ny, off = (np.ascontiguousarray(c) for c in cols)
    for poly in polygons:
        p_lo, p_hi = poly.min(axis=0), poly.max(axis=0)
        centre = poly.mean(axis=0)
        radius = float(np.max(np.hypot(*(poly - centre).T))) + 1e-6
        near = (hi_x >= p_lo[0]) & (lo_x <= p_hi[0]) & (hi_y >= p_lo[1]) & (lo_y <= p_hi[1])
        near &= np.abs(nx * centre[0] + ny * centre[1] - off) <= radius
        rows = np.flatnonzero(near)
        if not len(rows):
            continue
        idx = open_idx[rows]
        hit = segments_blocked(a[idx], b[idx], poly)
        if not hit.any():
            continue
        blocked[idx[hit]] = True
        keep = np.ones(len(open_idx), dtype=bool)
        keep[rows[hit]] = False
        open_idx = open_idx[keep]
        lo_x, lo_y, hi_x, hi_y = lo_x[keep], lo_y[keep], hi_x[keep], hi_y[keep]
        nx, ny, off = nx[keep], ny[keep], off[keep]
    return blocked


@dataclass(frozen=True, slots=True, kw_only=True)
class StaticGraph:
    """An environment's shared visibility graph.

    - ``vertices``: (k, 2), the sites (base, then the waypoints) and then the usable corners;
    - ``site_ids``: the sites' ids, in vertex order; ``site_index``: a site's vertex by position;
    - ``blocked[p, q]``: the segment between vertices p and q enters an obstacle (tested from the
      lower-numbered end, stored both ways);
    - ``edge_rows``/``edge_cols``/``edge_m``: the unblocked segments, both directions;
    - ``site_dist_m[s, v]`` / ``site_pred[s, v]``: shortest distance from site s to vertex v and
      v's predecessor on that path (-9999 where unreachable or at s).
    """

    obstacles: tuple[NDArray[np.float64], ...]
    vertices: NDArray[np.float64]
    site_ids: tuple[str, ...]
    site_index: dict[bytes, int]
    blocked: NDArray[np.bool_]
    edge_rows: NDArray[np.int64]
    edge_cols: NDArray[np.int64]
    edge_m: NDArray[np.float64]
    site_dist_m: NDArray[np.float64]
    site_pred: NDArray[np.int32]
    site_paths: PathEdges  # row s * n_sites + t: the edges of the path s -> t, in flying order
    path_edges: NDArray[np.int64]  # (columns, 2): each column's edge as (from, to) vertices

    @property
    def n_sites(self) -> int:
        return len(self.site_ids)

    @property
    def corners(self) -> NDArray[np.float64]:
        return self.vertices[self.n_sites:]

    @property
    def nbytes(self) -> int:
        arrays = (self.vertices, self.blocked, self.edge_rows, self.edge_cols, self.edge_m,
                  self.site_dist_m, self.site_pred, self.path_edges, self.site_paths.columns,
                  self.site_paths.indptr, *self.obstacles)
        return int(sum(a.nbytes for a in arrays))


def xy_key(xy: NDArray[np.float64]) -> bytes:
    return np.ascontiguousarray(xy, dtype=np.float64).tobytes()


def _usable_corners(obstacles: Sequence[NDArray[np.float64]], env: Environment
                    ) -> NDArray[np.float64]:
    corners = env.inflated_obstacles(extra_m=VERTEX_CLEARANCE_M)
    corner_pts = np.concatenate(corners) if corners else np.zeros((0, 2))
    if len(corner_pts):
        # Corners that fall inside a neighbouring obstacle are unusable.
        inside = np.zeros(len(corner_pts), dtype=bool)
        for poly in obstacles:
            inside |= points_inside(corner_pts, poly)
        corner_pts = corner_pts[~inside]
    return corner_pts


def make_static_graph(env: Environment) -> StaticGraph:
    obstacles = tuple(env.inflated_obstacles())
    sites = (env.base, *env.waypoints)
    site_xy = np.array([[s.east_m, s.north_m] for s in sites], dtype=np.float64)
    vertices = np.concatenate([site_xy, _usable_corners(obstacles, env)])
    k = len(vertices)
    # A request tests a segment from its lower-numbered end and keeps this vertex order (sites,
    # then corners), so the upper triangle is every test a request would make.
    pp, qq = np.triu_indices(k, 1)
    hit = blocked_segments(vertices[pp], vertices[qq], obstacles)
    blocked = np.zeros((k, k), dtype=bool)
    blocked[pp, qq] = hit
    blocked[qq, pp] = hit
    free = ~hit
    length = np.maximum(np.linalg.norm(vertices[qq[free]] - vertices[pp[free]], axis=1), 1e-9)
    rows = np.concatenate([pp[free], qq[free]])
    cols = np.concatenate([qq[free], pp[free]])
    weights = np.concatenate([length, length])
    dist, pred = shortest_paths(k, rows, cols, weights, np.arange(len(sites)))
    site_index: dict[bytes, int] = {}
    for idx, xy in enumerate(site_xy):
        site_index.setdefault(xy_key(xy), idx)
    site_paths, path_edges = _site_paths(pred, k)
    arrays = (vertices, blocked, rows, cols, weights, dist, pred, path_edges)
    for a in arrays:
        a.setflags(write=False)
    return StaticGraph(obstacles=obstacles, vertices=vertices,
                       site_ids=tuple(s.id for s in sites), site_index=site_index,
                       blocked=blocked, edge_rows=rows, edge_cols=cols, edge_m=weights,
                       site_dist_m=dist, site_pred=pred, site_paths=site_paths,
                       path_edges=path_edges)


def _site_paths(pred: NDArray[np.int32], k: int) -> tuple[PathEdges, NDArray[np.int64]]:
    """Which edges each site-to-site path takes, in flying order (``PathEdges``), and the edges
    as (from, to) vertices."""
    n = len(pred)
    src = np.repeat(np.arange(n), n)
    cur = np.tile(np.arange(n), n)
    reachable = (pred[src, cur] >= 0) | (src == cur)
    cur = np.where(reachable, cur, src)  # an unreachable pair gets no edges
    steps = [cur]
    while True:
        active = cur != src
        if not active.any():
            break
        cur = np.where(active, pred[src, cur], cur).astype(np.int64)
        steps.append(cur)
    back = np.stack(steps, axis=1)  # end, ..., start, then start repeated
    prev, nxt = back[:, 1:][:, ::-1], back[:, :-1][:, ::-1]  # flying order
    live = prev != nxt
    rows, along = np.nonzero(live)
    keys = prev[rows, along] * k + nxt[rows, along]
    used = np.zeros(k * k, dtype=bool)  # a mask, not a sort: k^2 is small beside the keys
    used[keys] = True
    edges = np.flatnonzero(used)
    column = np.cumsum(used)[keys] - 1
    indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=n * n))])
    columns = column.ravel().astype(np.int64)
    for a in (indptr, columns):
        a.setflags(write=False)
    return (PathEdges(indptr=indptr, columns=columns, n_columns=len(edges)),
            np.column_stack([edges // k, edges % k]))


@dataclass(frozen=True, slots=True, kw_only=True)
class PathEdges:
    """Each row's edges (a path's, in flying order) as compressed rows: row r's columns are
    ``columns[indptr[r]:indptr[r + 1]]``."""

    indptr: NDArray[np.int64]
    columns: NDArray[np.int64]
    n_columns: int

    def sums(self, costs: NDArray[np.float64]) -> NDArray[np.float64]:
        """Each row's total of ``costs`` (n_columns, m), its columns added in row order from
        zero (a sparse matrix of ones times ``costs`` adds the same terms in the same order)."""
        n_rows = len(self.indptr) - 1
        lengths = np.diff(self.indptr)
        out = np.zeros((n_rows, *costs.shape[1:]))
        for pos in range(int(lengths.max()) if n_rows else 0):
            rows = np.flatnonzero(lengths > pos)
            out[rows] += costs[self.columns[self.indptr[rows] + pos]]
        return out


_static_cache: OrderedDict[bytes, StaticGraph] = OrderedDict()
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
    h.update("\0".join(s.id for s in sites).encode())
    h.update(np.array([[s.east_m, s.north_m, s.alt_m] for s in sites], dtype=np.float64).tobytes())
    return h.digest()


def static_graph(env: Environment) -> StaticGraph:
    """The environment's static graph from a small per-process LRU cache keyed by content."""
    key = _environment_key(env)
    with _static_lock:
        hit = _static_cache.get(key)
        if hit is not None:
            _static_cache.move_to_end(key)
            return hit
    made = make_static_graph(env)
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
