"""The flown path of a mission, as far as a file tells it (no performance model here)."""

from __future__ import annotations

import math

from missions.commands import GLOBAL_FRAMES, MavCmd
from missions.formats.document import PlanDocument

EARTH_RADIUS_M = 6_371_008.8  # mean radius: haversine is a sphere model, good to ~0.5 %


def path_points(doc: PlanDocument) -> list[tuple[float, float]]:
    """(lat, lon) of home, then of every positional NAV item in order; RTL returns to home."""
    home = doc.home
    points: list[tuple[float, float]] = []
    if home is not None:
        points.append((home.lat_deg, home.lon_deg))
    for item in doc.items:
        if item.command == MavCmd.NAV_RETURN_TO_LAUNCH and home is not None:
            points.append((home.lat_deg, home.lon_deg))
        elif item.is_nav and item.frame in GLOBAL_FRAMES and math.isfinite(item.x) and math.isfinite(item.y):
            if item.x == 0.0 and item.y == 0.0 and home is not None:
                continue  # takeoff/land "here": QGC writes 0, 0 for the current position
            points.append((item.x, item.y))
    return points


def haversine_m(a: tuple[float, float], b: tuple[float, float]) -> float:
    lat1, lon1, lat2, lon2 = map(math.radians, (*a, *b))
    h = math.sin((lat2 - lat1) / 2) ** 2 + math.cos(lat1) * math.cos(lat2) * math.sin((lon2 - lon1) / 2) ** 2
    return 2 * EARTH_RADIUS_M * math.asin(min(1.0, math.sqrt(h)))


def path_length_m(doc: PlanDocument) -> float:
    """Horizontal distance along path_points (climbs and descents are not counted)."""
    pts = path_points(doc)
    return sum(haversine_m(a, b) for a, b in zip(pts, pts[1:]))
