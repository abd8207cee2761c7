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


_REACH_SLACK_M = 1e-6  # distances: far beyond any rounding of coordinates within 50 km
_ANGLE_SLACK = 1e-9  # radians: far beyond atan2's and arcsin's rounding (about 1e-12 here)
_ROW_KEY = 8.0  # a pair's sort key: its row times this plus its direction + pi (in 0..2 pi)


def blocked_pairs(points: NDArray[np.float64], polygons: Sequence[NDArray[np.float64]]
                  ) -> NDArray[np.bool_]:
    """Which segments points[p] -> points[q], p < q, enter some polygon's interior, in the
    order of ``np.triu_indices(len(points), 1)``: what ``blocked_segments`` says of them.

    Each polygon runs the same exact test on fewer candidates: the segments not yet known blocked
    whose direction from p lies in the cone from p that the polygon's circumscribed circle spans
    (every direction, from inside the circle), that reach that circle and whose bounding box
    meets the polygon's. Each row's segments are sorted by direction once, so a polygon finds
    its candidates by binary search, row by row, instead of scanning every segment; the polygons
    that span the widest cones go first, and the blocked segments leave the sorted rows as they
    accumulate, so later polygons search fewer.
    """
    k = len(points)
    pp, qq = np.triu_indices(k, 1)
    blocked = np.zeros(len(pp), dtype=bool)
    if not len(pp):
        return blocked
    x, y = np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1])
    dx, dy = x[qq] - x[pp], y[qq] - y[pp]
    length = np.hypot(dx, dy)
    key = pp * _ROW_KEY + (np.arctan2(dy, dx) + np.pi)
    del dx, dy
    order = np.argsort(key, kind="stable")  # pair ids, row by row, by direction
    sorted_key = key[order]
    del key
    rows = np.arange(k - 1)  # the rows that hold segments
    base = rows * _ROW_KEY
    row_start = np.searchsorted(sorted_key, np.append(base, k * _ROW_KEY))
    two_pi = 2.0 * np.pi
    cones = []
    for poly in polygons:
        centre = poly.mean(axis=0)
        radius = float(np.max(np.hypot(*(poly - centre).T))) + 1e-6
        cx, cy = centre[0] - x[:-1], centre[1] - y[:-1]
        dist = np.hypot(cx, cy)
        inside = dist <= radius + _REACH_SLACK_M
        half = np.arcsin(np.minimum(radius / np.where(inside, 1.0, dist), 1.0)) + _ANGLE_SLACK
        cones.append((poly, radius, dist, inside, half, np.arctan2(cy, cx) + np.pi))
    # Widest cones first (only the order of the polygons changes: the result is an OR).
    width = [float(np.where(c[3], np.pi, c[4]).sum()) for c in cones]
    newly = 0
    for index in np.argsort(width, kind="stable")[::-1]:
        poly, radius, dist, inside, half, mid = cones[index]
        if newly > len(order) // 20:  # drop the blocked segments from the sorted rows
            alive = ~blocked[order]
            order, sorted_key = order[alive], sorted_key[alive]
            row_start = np.searchsorted(sorted_key, np.append(base, k * _ROW_KEY))
            newly = 0
        lo, hi = mid - half, mid + half  # within -pi/2..5 pi/2: at most one end wraps
        spans = [(np.maximum(lo, 0.0), np.minimum(hi, two_pi), ~inside),
                 (lo + two_pi, np.full_like(lo, two_pi), ~inside & (lo < 0.0)),
                 (np.zeros_like(hi), hi - two_pi, ~inside & (hi > two_pi))]
        starts, stops = [row_start[:-1][inside]], [row_start[1:][inside]]
        for s_lo, s_hi, use in spans:
            starts.append(np.searchsorted(sorted_key, base[use] + s_lo[use], side="left"))
            stops.append(np.searchsorted(sorted_key, base[use] + s_hi[use], side="right"))
        start, stop = np.concatenate(starts), np.concatenate(stops)
        count = np.maximum(stop - start, 0)
        total = int(count.sum())
        if not total:
            continue
        first = np.cumsum(count) - count
        seg = order[np.repeat(start - first, count) + np.arange(total)]
        p_of = pp[seg]
        keep = ~blocked[seg] & (length[seg] >= dist[p_of] - radius - _REACH_SLACK_M)
        seg, p_of = seg[keep], p_of[keep]
        q_of = qq[seg]
        p_lo, p_hi = poly.min(axis=0), poly.max(axis=0)
        ax, ay, bx, by = x[p_of], y[p_of], x[q_of], y[q_of]
        keep = ((np.maximum(ax, bx) >= p_lo[0]) & (np.minimum(ax, bx) <= p_hi[0])
                & (np.maximum(ay, by) >= p_lo[1]) & (np.minimum(ay, by) <= p_hi[1]))
        seg, p_of, q_of = seg[keep], p_of[keep], q_of[keep]
        if not len(seg):
            continue
        hit = segments_blocked(points[p_of], points[q_of], poly)
        blocked[seg[hit]] = True
        newly += int(hit.sum())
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
    hit = blocked_pairs(vertices, obstacles)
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
    as (from, to) vertices.

    The paths are walked back from their ends all at once, only the pairs still walking taking
    part in each step; each step's edge goes straight to its place in its row, which is known
    once the path's length is: the j-th edge from the end of a path of h edges is its
    (h - 1 - j)-th in flying order."""
    n = len(pred)
    # Pair and edge numbers in 32 bits while they fit (they do up to k = 46,340 vertices).
    index = np.int32 if k * k < 2**31 and n * n < 2**31 else np.int64
    flat = pred.ravel().astype(index)
    pair = np.arange(n * n, dtype=index)
    src, cur = pair // n, pair % n
    walking = (src != cur) & (flat[src * k + cur] >= 0)  # an unreachable pair gets no edges
    pair, src, cur = pair[walking], src[walking], cur[walking]
    del walking
    owners, steps, keys = [], [], []
    step = 0
    while len(pair):
        prev = flat[src * k + cur]
        owners.append(pair)
        steps.append(np.full(len(pair), step, dtype=index))
        keys.append(prev * k + cur)
        go_on = prev != src
        pair, src, cur = pair[go_on], src[go_on], prev[go_on]
        step += 1
    owner = np.concatenate(owners) if owners else np.zeros(0, dtype=index)
    del owners
    hops = np.bincount(owner, minlength=n * n).astype(index)
    indptr = np.zeros(n * n + 1, dtype=np.int64)
    np.cumsum(hops, out=indptr[1:])
    place = indptr[owner].astype(index if indptr[-1] < 2**31 else np.int64)
    place += hops[owner] - 1
    del owner, hops
    place -= np.concatenate(steps) if steps else np.zeros(0, dtype=index)
    del steps
    key = np.concatenate(keys) if keys else np.zeros(0, dtype=index)
    del keys
    keys_in_order = np.empty_like(key)
    keys_in_order[place] = key
    del key, place
    used = np.zeros(k * k, dtype=bool)  # a mask, not a sort: k^2 is small beside the keys
    used[keys_in_order] = True
    edges = np.flatnonzero(used)
    column = np.cumsum(used, dtype=index)[keys_in_order] - 1
    del keys_in_order
    for a in (indptr, column):
        a.setflags(write=False)
    return (PathEdges(indptr=indptr, columns=column, n_columns=len(edges)),
            np.column_stack([edges // k, edges % k]))


@dataclass(frozen=True, slots=True, kw_only=True)
class PathEdges:
    """Each row's edges (a path's, in flying order) as compressed rows: row r's columns are
    ``columns[indptr[r]:indptr[r + 1]]``."""

    indptr: NDArray[np.int64]
    columns: NDArray[np.signedinteger]  # 32 bits where the edge numbers fit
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
