"""Mission files: QGC .plan, QGC WPL 110 .waypoints, our YAML mission, GeoJSON.

Every format reads into a PlanDocument and writes from one; ``prepare`` decides whether a
document can go to a target format (refusing what it cannot carry rather than dropping it).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from missions.bounded import read_bounded
from missions.errors import MissionFormatError
from missions.file_formats import EXTENSIONS as EXTENSIONS
from missions.file_formats import Format as Format
from missions.formats import geojson, qgc_plan, wpl110, yaml_mission
from missions.formats.atomic import write_text_atomic
from missions.formats.check import problems
from missions.formats.document import (
    ComplexItem as ComplexItem,
    Fence as Fence,
    FenceCircle as FenceCircle,
    FencePolygon as FencePolygon,
    PlanDocument as PlanDocument,
    RallyPoint as RallyPoint,
)
from missions.items import Flavour
from missions.mission import GeoPoint


_MODULES = {Format.PLAN: qgc_plan, Format.WAYPOINTS: wpl110, Format.YAML: yaml_mission,
            Format.GEOJSON: geojson}
NEEDS_HOME = frozenset({Format.PLAN, Format.WAYPOINTS})


def guess_format(path: Path | str) -> Format:
    suffix = Path(path).suffix.lower()
    if suffix not in EXTENSIONS:
        known = ", ".join(EXTENSIONS)
        raise ValueError(f"{path}: cannot tell the format from {suffix or 'no extension'!r} "
                         f"(known: {known}; or pass --from/--to)")
    return EXTENSIONS[suffix]


def loads(data: bytes | str, fmt: Format | str, *, file: str,
          flavour: Flavour | str | None = None) -> PlanDocument:
    """Parse a file's content; raises MissionFormatError (with a line) and nothing else."""
    return _MODULES[Format(fmt)].read(data, file=file, flavour=None if flavour is None else Flavour(flavour))


def dumps(doc: PlanDocument, fmt: Format | str) -> str:
    return _MODULES[Format(fmt)].dumps(doc)


def read_file(path: Path | str, fmt: Format | str | None = None,
              flavour: Flavour | str | None = None) -> PlanDocument:
    """Read a mission file (a regular file of at most missions.bounded.MAX_FILE_BYTES)."""
    path = Path(path)
    fmt = fmt or guess_format(path)
    return loads(read_bounded(path), fmt, file=str(path), flavour=flavour)


def prepare(doc: PlanDocument, target: Format | str, *, file: str, origin: GeoPoint | None = None,
            flavour: Flavour | str | None = None, lossy: bool = False,
            allow_empty: bool = False) -> PlanDocument:
    """The document as it will be written to ``target``, or MissionFormatError saying why not.

    ``origin`` supplies a home only when the document has none. ``lossy`` allows dropping a
    geofence and rally points that the target cannot carry; complex items are always refused,
    because dropping them would silently shorten the mission. An empty mission is refused
    unless ``allow_empty``.
    """
    target = Format(target)
    found = problems(doc, file=file, allow_empty=allow_empty)
    if found:
        raise found[0]
    changes: dict[str, object] = {}
    if flavour is not None:
        changes["flavour"] = Flavour(flavour)
    if doc.home is None and origin is not None:
        changes["mission"] = dataclasses.replace(doc.mission, home=origin)
    elif doc.home is None and target in NEEDS_HOME:
        raise MissionFormatError(file=file, line=None, field="home",
                                 problem=f"a .{target.value} file needs a home: pass --origin LAT,LON,ALT")
    if target is not Format.PLAN:
        if doc.complex_items:
            c = doc.complex_items[0]
            raise MissionFormatError(
                file=file, line=None, field=f"mission item {c.index + 1}",
                problem=(f"a QGC complex item ({c.kind}) cannot be written to .{target.value}; "
                         f"expand it in QGroundControl or keep the .plan"),
                value=f"{len(doc.complex_items)} complex item(s)",
            )
        changes.update(item_extras=(), plan_extras={}, raw_jumps=frozenset())
    if target is Format.WAYPOINTS and (doc.fence or doc.rally):
        if not lossy:
            raise MissionFormatError(
                file=file, line=None, field="geoFence/rallyPoints",
                problem=".waypoints carries mission items only; pass --lossy to drop the geofence and rally points",
                value=f"{len(doc.fence.polygons) + len(doc.fence.circles)} fence shapes, {len(doc.rally)} rally points",
            )
        changes.update(fence=Fence(), rally=())
    return dataclasses.replace(doc, **changes) if changes else doc


def convert_file(src: Path | str, dst: Path | str, *, src_format: Format | str | None = None,
                 dst_format: Format | str | None = None, origin: GeoPoint | None = None,
                 flavour: Flavour | str | None = None, lossy: bool = False,
                 allow_empty: bool = False) -> PlanDocument:
    """Read, check, and atomically write; on any refusal ``dst`` is left as it was."""
    src, dst = Path(src), Path(dst)
    target = Format(dst_format) if dst_format else guess_format(dst)
    doc = read_file(src, src_format, flavour)
    ready = prepare(doc, target, file=str(src), origin=origin, flavour=flavour, lossy=lossy,
                    allow_empty=allow_empty)
    write_text_atomic(dst, dumps(ready, target))
    return ready


__all__ = [
    "EXTENSIONS", "Format", "MissionFormatError", "convert_file", "dumps",
    "guess_format", "loads", "prepare", "problems", "read_file", "write_text_atomic",
]
