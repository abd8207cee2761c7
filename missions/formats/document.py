"""The container every mission file format reads into and writes from.

A ``PlanDocument`` is a Mission plus what travels with it in a QGroundControl plan: geofence,
rally points, plan speeds, and the keys only QGC understands (complex items, UI keys), kept
verbatim so that a .plan -> .plan conversion loses nothing.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from missions.commands import MavCmd
from missions.items import Flavour
from missions.mission import GeoPoint, Mission, MissionItem


@dataclass(frozen=True, slots=True, kw_only=True)
class FencePolygon:
    inclusion: bool
    vertices_deg: tuple[tuple[float, float], ...]  # (lat, lon) pairs, not closed
    version: int = 1


@dataclass(frozen=True, slots=True, kw_only=True)
class FenceCircle:
    inclusion: bool
    lat_deg: float
    lon_deg: float
    radius_m: float
    version: int = 1


@dataclass(frozen=True, slots=True, kw_only=True)
class Fence:
    polygons: tuple[FencePolygon, ...] = ()
    circles: tuple[FenceCircle, ...] = ()

    def __bool__(self) -> bool:
        return bool(self.polygons or self.circles)


@dataclass(frozen=True, slots=True, kw_only=True)
class RallyPoint:
    """A rally point; QGC stores its altitude relative to home."""

    lat_deg: float
    lon_deg: float
    alt_rel_m: float


@dataclass(frozen=True, slots=True, kw_only=True)
class ComplexItem:
    """A QGC complex item (survey, corridor scan...), kept verbatim.

    ``index`` is where it sits: before mission item ``index`` (== len(items) means at the end).
    """

    index: int
    body: dict[str, object]

    @property
    def kind(self) -> str:
        return str(self.body.get("complexItemType", "?"))


@dataclass(frozen=True, slots=True, kw_only=True)
class PlanDocument:
    """A mission and everything a mission file may carry alongside it.

    DO_JUMP param1 is the 1-based number of the target item (home would be 0), the numbering
    QGC's doJumpId and a WPL 110 file's index column share; it is the same for both flavours.
    """

    mission: Mission
    flavour: Flavour = Flavour.PX4
    fence: Fence = Fence()
    rally: tuple[RallyPoint, ...] = ()
    cruise_speed_m_s: float = 15.0  # QGC defaults, so formats without speeds stay writable
    hover_speed_m_s: float = 5.0
    complex_items: tuple[ComplexItem, ...] = ()
    # QGC-only keys of each simple item (doJumpId, Altitude, AltitudeMode...), by item index.
    item_extras: tuple[dict[str, object], ...] = ()
    # Top-level plan keys kept verbatim: firmwareType, vehicleType, groundStation, unknown keys.
    plan_extras: dict[str, object] = field(default_factory=dict)
    # Indices of DO_JUMPs whose param1 is still a raw doJumpId (the target is inside a complex item).
    raw_jumps: frozenset[int] = frozenset()
    # Where mission item i came from in its file (1-based line), for problem reports.
    locate: Callable[[int], int | None] | None = field(default=None, compare=False)

    @property
    def items(self) -> tuple[MissionItem, ...]:
        return self.mission.items

    @property
    def home(self) -> GeoPoint | None:
        return self.mission.home

    def line_of(self, index: int) -> int | None:
        return self.locate(index) if self.locate is not None else None


def same_float(a: float, b: float) -> bool:
    """Equality that treats NaN as equal to NaN (files keep NaN; == does not)."""
    return a == b or (math.isnan(a) and math.isnan(b))


def same_item(a: MissionItem, b: MissionItem) -> bool:
    return (
        a.command == b.command and a.frame == b.frame and a.autocontinue == b.autocontinue
        and all(same_float(p, q) for p, q in zip(a.params(), b.params(), strict=True))
    )


def same_items(a: tuple[MissionItem, ...], b: tuple[MissionItem, ...]) -> bool:
    return len(a) == len(b) and all(same_item(p, q) for p, q in zip(a, b, strict=True))


def command_name(command: int) -> str | None:
    try:
        return MavCmd(command).name
    except ValueError:
        return None
