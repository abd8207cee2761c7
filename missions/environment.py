"""The operating environment: an urban area in local ENU metres with a geodetic origin.

Buildings are convex footprints with heights; those that reach the flight level (height plus
vertical clearance above the lowest waypoint) are obstacles, the rest are overflown.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from missions.geo import GeodeticOrigin, enu_to_geodetic
from missions.geometry import inflate_convex, is_convex_ccw, points_inside, signed_area


@dataclass(frozen=True, slots=True, kw_only=True)
class Building:
    id: str
    height_m: float
    footprint_enu_m: NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class Site:
    """A named point: the base or a waypoint. ``alt_m`` is above the origin (relative)."""

    id: str
    east_m: float
    north_m: float
    alt_m: float
    dwell_s: float | None = None  # the inspection hold there; None: the scenario's default

    @property
    def enu_m(self) -> NDArray[np.float64]:
        return np.array([self.east_m, self.north_m, self.alt_m])


@dataclass(frozen=True, slots=True, kw_only=True)
class Environment:
    name: str
    source: str
    origin: GeodeticOrigin
    area_enu_m: tuple[float, float, float, float]  # east_min, east_max, north_min, north_max
    cruise_alt_m: float
    obstacle_margin_m: float
    vertical_clearance_m: float
    base: Site
    buildings: tuple[Building, ...]
    waypoints: tuple[Site, ...]
    trajectories: dict[str, tuple[str, ...]]

    @property
    def area_m2(self) -> float:
        e0, e1, n0, n1 = self.area_enu_m
        return (e1 - e0) * (n1 - n0)

    def waypoint(self, wp_id: str) -> Site:
        for w in self.waypoints:
            if w.id == wp_id:
                return w
        raise KeyError(wp_id)

    def dwell_s(self, site_id: str, default_s: float) -> float:
        """The dwell a plan holds at a waypoint (base: none)."""
        if site_id == self.base.id:
            return 0.0
        w = self.waypoint(site_id)
        return default_s if w.dwell_s is None else w.dwell_s

    def waypoint_ids(self) -> tuple[str, ...]:
        return tuple(w.id for w in self.waypoints)

    def obstacles(self) -> tuple[Building, ...]:
        """Buildings tall enough to block flight at the lowest waypoint altitude."""
        lowest = min([self.cruise_alt_m, *(w.alt_m for w in self.waypoints)])
        return tuple(b for b in self.buildings if b.height_m + self.vertical_clearance_m > lowest)

    def inflated_obstacles(self, extra_m: float = 0.0) -> list[NDArray[np.float64]]:
        return [inflate_convex(b.footprint_enu_m, self.obstacle_margin_m + extra_m)
                for b in self.obstacles()]

    def blocked_points(self, points_enu_m: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Which points (k, 2+) lie inside an inflated obstacle."""
        pts = np.asarray(points_enu_m, dtype=np.float64)[:, :2]
        out = np.zeros(len(pts), dtype=bool)
        for poly in self.inflated_obstacles():
            out |= points_inside(pts, poly)
        return out

    def to_geodetic(self, enu_m: NDArray[np.float64]) -> NDArray[np.float64]:
        return enu_to_geodetic(self.origin, enu_m)


def check_footprint(points: list[list[float]]) -> tuple[NDArray[np.float64] | None, str | None]:
    """A validated CCW convex footprint, or the reason it is not one."""
    pairs = "must be a list of at least 3 [east_m, north_m] pairs"
    if not isinstance(points, list) or len(points) < 3 or not all(
        isinstance(p, list) and len(p) == 2
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in p) for p in points
    ):
        return None, pairs
    poly = np.asarray(points, dtype=np.float64)
    if not np.all(np.isfinite(poly)):
        return None, "coordinates must be finite"
    if signed_area(poly) < 0:
        poly = poly[::-1].copy()
    if not is_convex_ccw(poly):
        return None, "footprint must be a convex polygon (split concave buildings)"
    return poly, None


def environment_path(source: str | Path) -> Path:
    return Path(source)
