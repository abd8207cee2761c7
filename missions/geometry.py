"""Planar geometry for obstacle avoidance: convex polygon inflation, segment-vs-polygon tests.

Buildings are convex footprints. A segment is blocked when it enters a polygon's interior;
touching the boundary is allowed, which is what lets a shortest path run along an inflated edge.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

EPS_M = 1e-7


def signed_area(poly: NDArray[np.float64]) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def is_convex_ccw(poly: NDArray[np.float64]) -> bool:
    """True for a strictly convex, counter-clockwise polygon of at least 3 vertices."""
    if len(poly) < 3:
        return False
    e = np.roll(poly, -1, axis=0) - poly
    cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    return bool(np.all(cross > 1e-9))


def outward_normals(poly: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Unit outward normals of a CCW convex polygon's edges and each edge's offset n . v."""
    e = np.roll(poly, -1, axis=0) - poly
    n = np.stack([e[:, 1], -e[:, 0]], axis=1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return n, np.einsum("ij,ij->i", n, poly)


def inflate_convex(poly: NDArray[np.float64], margin_m: float) -> NDArray[np.float64]:
    """Offset every edge outward by ``margin_m`` (mitred corners: a superset of the true buffer)."""
    n, c = outward_normals(poly)
    c = c + margin_m
    k = len(poly)
    out = np.empty_like(poly)
    for i in range(k):
        # Vertex i joins edge i-1 and edge i: intersect their offset lines.
        a = np.array([n[i - 1], n[i]])
        out[i] = np.linalg.solve(a, np.array([c[i - 1], c[i]]))
    return out


def points_inside(points: NDArray[np.float64], poly: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Points (k, 2) strictly inside a convex CCW polygon."""
    n, c = outward_normals(poly)
    return np.all(points @ n.T < c - EPS_M, axis=1)


def segments_blocked(
    a: NDArray[np.float64], b: NDArray[np.float64], poly: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """Which segments a->b (each (k, 2)) enter the interior of a convex CCW polygon.

    Separating-axis test on the polygon's edge normals and each segment's own normal.
    """
    n, c = outward_normals(poly)
    pa, pb = a @ n.T, b @ n.T
    separated = np.any(np.minimum(pa, pb) >= c - EPS_M, axis=1)
    d = b - a
    m = np.stack([-d[:, 1], d[:, 0]], axis=1)
    m_len = np.linalg.norm(m, axis=1)
    m = m / np.where(m_len > 0, m_len, 1.0)[:, None]
    proj_poly = m @ poly.T
    s = np.einsum("ij,ij->i", m, a)
    separated |= (s <= proj_poly.min(axis=1) + EPS_M) | (s >= proj_poly.max(axis=1) - EPS_M)
    return ~separated


def point_segment_distance(
    points: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Distance from each point (p, d) to each segment (s, d) -> (p, s)."""
    ab = b - a
    ab2 = np.einsum("ij,ij->i", ab, ab)
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("psd,sd->ps", ap, ab) / np.where(ab2 > 0, ab2, 1.0), 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=-1)
