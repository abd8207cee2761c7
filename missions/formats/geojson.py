"""GeoJSON (RFC 7946) for maps: a FeatureCollection that also reads back as a mission.

Features, each told apart by ``properties.role``: ``home`` (Point), ``path`` (LineString from home
through the positional items; ignored on reading when items are present), ``item`` (one per
mission item, in order: a Point [lon, lat, alt] when the item has a finite global position,
otherwise no geometry and x/y/z in the properties), ``fence`` (Polygon), ``fence_circle`` (Point
with radius_m) and ``rally`` (Point). Plan settings sit in a top-level ``uav_replan`` member.
A collection with no item features but a LineString reads as plain waypoints along that line.
NaN params are null. Coordinates are written in full double precision.
"""

from __future__ import annotations

import json
import math

from missions.commands import GLOBAL_FRAMES, MavFrame
from missions.formats.document import (
    Fence, FenceCircle, FencePolygon, PlanDocument, RallyPoint, command_name,
)
from missions.formats.jsonloc import JsonSource, Path
from missions.items import Flavour
from missions.mission import GeoPoint, Mission, MissionItem, waypoint

MEMBER = "uav_replan"


def _positional(item: MissionItem) -> bool:
    return item.frame in GLOBAL_FRAMES and all(math.isfinite(v) for v in (item.x, item.y, item.z))


def _num_or_null(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _feature(geometry: dict[str, object] | None, properties: dict[str, object]) -> dict[str, object]:
    return {"type": "Feature", "geometry": geometry, "properties": properties}


def _point(lat: float, lon: float, alt: float | None = None) -> dict[str, object]:
    coords = [lon, lat] if alt is None else [lon, lat, alt]
    return {"type": "Point", "coordinates": coords}


def to_json(doc: PlanDocument) -> dict[str, object]:
    features: list[dict[str, object]] = []
    path: list[list[float]] = []
    if doc.home is not None:
        h = doc.home
        features.append(_feature(_point(h.lat_deg, h.lon_deg, h.alt_amsl_m), {"role": "home"}))
        path.append([h.lon_deg, h.lat_deg, h.alt_amsl_m])
    items: list[dict[str, object]] = []
    for seq, item in enumerate(doc.items, start=1):
        props: dict[str, object] = {
            "role": "item", "seq": seq, "command": int(item.command),
            "command_name": command_name(item.command), "frame": int(item.frame),
            "params": [_num_or_null(v) for v in (item.param1, item.param2, item.param3, item.param4)],
            "autocontinue": item.autocontinue,
        }
        geometry = None
        if _positional(item):
            geometry = _point(item.x, item.y, item.z)
            if item.is_nav:
                path.append([item.y, item.x, item.z])
        else:
            props.update(x=_num_or_null(item.x), y=_num_or_null(item.y), z=_num_or_null(item.z))
        items.append(_feature(geometry, props))
    if len(path) >= 2:
        features.append(_feature({"type": "LineString", "coordinates": path}, {"role": "path"}))
    features.extend(items)
    for p in doc.fence.polygons:
        ring = [[lon, lat] for lat, lon in p.vertices_deg]
        ring += ring[:1]  # RFC 7946 rings are closed
        features.append(_feature({"type": "Polygon", "coordinates": [ring]},
                                 {"role": "fence", "inclusion": p.inclusion}))
    for c in doc.fence.circles:
        features.append(_feature(_point(c.lat_deg, c.lon_deg),
                                 {"role": "fence_circle", "inclusion": c.inclusion, "radius_m": c.radius_m}))
    for r in doc.rally:
        features.append(_feature(_point(r.lat_deg, r.lon_deg, r.alt_rel_m), {"role": "rally"}))
    return {
        "type": "FeatureCollection",
        MEMBER: {"kind": "mission", "version": 1, "flavour": doc.flavour.value,
                 "cruise_speed_m_s": doc.cruise_speed_m_s, "hover_speed_m_s": doc.hover_speed_m_s},
        "features": features,
    }


def dumps(doc: PlanDocument) -> str:
    """One feature per line: diffable, and the fast C encoder does the work."""
    body = to_json(doc)
    features = body.pop("features")
    head = json.dumps(body, allow_nan=False)[:-1]
    rows = ",\n".join(json.dumps(f, allow_nan=False) for f in features)  # type: ignore[attr-defined]
    return f'{head}, "features": [\n{rows}\n]}}\n'



def read(data: bytes | str, *, file: str, flavour: Flavour | None = None) -> PlanDocument:
    src = JsonSource(data, file=file)
    root = src.obj(src.root, [])
    if root.get("type") != "FeatureCollection":
        raise src.error(["type"], 'must be "FeatureCollection"', root.get("type"))
    meta = src.obj(root.get(MEMBER, {}), [MEMBER])
    if meta.get("kind", "mission") != "mission":
        raise src.error([MEMBER, "kind"], 'must be "mission"', meta.get("kind"))
    version = meta.get("version", 1)
    if isinstance(version, bool) or version != 1:
        raise src.error([MEMBER, "version"], "must be 1", version)
    if flavour is None:
        raw = meta.get("flavour", Flavour.PX4.value)
        if not isinstance(raw, str) or raw not in {f.value for f in Flavour}:
            raise src.error([MEMBER, "flavour"], "must be px4 or ardupilot", raw)
        flavour = Flavour(raw)
    cruise = src.num(meta.get("cruise_speed_m_s", 15.0), [MEMBER, "cruise_speed_m_s"])
    hover = src.num(meta.get("hover_speed_m_s", 5.0), [MEMBER, "hover_speed_m_s"])

    home: GeoPoint | None = None
    items: list[MissionItem] = []
    item_paths: list[list[str | int]] = []
    lines: list[list[float]] | None = None
    polygons: list[FencePolygon] = []
    circles: list[FenceCircle] = []
    rally: list[RallyPoint] = []
    for i, raw_f in enumerate(src.arr(root.get("features"), ["features"])):
        fp: list[str | int] = ["features", i]
        feature = src.obj(raw_f, fp)
        props = feature.get("properties")
        props = src.obj(props, [*fp, "properties"]) if props is not None else {}
        geometry = feature.get("geometry")
        geometry = src.obj(geometry, [*fp, "geometry"]) if geometry is not None else None
        role = props.get("role")
        gp: list[str | int] = [*fp, "geometry"]
        if role == "home":
            lat, lon, alt = _point_coords(src, geometry, gp, need_alt=True)
            try:
                home = GeoPoint(lat_deg=lat, lon_deg=lon, alt_amsl_m=alt)
            except ValueError as exc:
                raise src.error(gp, str(exc)) from None
        elif role == "item":
            if props.get("seq", len(items) + 1) != len(items) + 1:
                raise src.error([*fp, "properties", "seq"], f"must be {len(items) + 1}", props.get("seq"))
            items.append(_item(src, props, geometry, fp))
            item_paths.append(fp)
        elif role == "fence":
            polygons.append(_polygon(src, props, geometry, fp))
        elif role == "fence_circle":
            lat, lon, _ = _point_coords(src, geometry, gp, need_alt=False)
            circles.append(FenceCircle(
                inclusion=src.bool_(props.get("inclusion", True), [*fp, "properties", "inclusion"]),
                lat_deg=lat, lon_deg=lon,
                radius_m=src.num(props.get("radius_m"), [*fp, "properties", "radius_m"]),
            ))
        elif role == "rally":
            lat, lon, alt = _point_coords(src, geometry, gp, need_alt=False)
            rally.append(RallyPoint(lat_deg=lat, lon_deg=lon, alt_rel_m=alt))
        elif geometry is not None and geometry.get("type") == "LineString" and lines is None:
            coords = src.arr(geometry.get("coordinates"), [*gp, "coordinates"])
            lines = [_position(src, c, [*gp, "coordinates", j]) for j, c in enumerate(coords)]
    if not items and lines:
        # A foreign line (drawn on a map): its vertices become plain waypoints.
        items = [waypoint(lat_deg=c[1], lon_deg=c[0], alt_rel_m=c[2] if len(c) > 2 else 0.0)
                 for c in lines]

    def locate(index: int) -> int | None:
        return src.locator.line(item_paths[index]) if 0 <= index < len(item_paths) else None

    return PlanDocument(
        mission=Mission(items=tuple(items), home=home), flavour=flavour,
        fence=Fence(polygons=tuple(polygons), circles=tuple(circles)), rally=tuple(rally),
        cruise_speed_m_s=cruise, hover_speed_m_s=hover, locate=locate,
    )


def _position(src: JsonSource, raw: object, path: Path) -> list[float]:
    coords = src.arr(raw, path)
    if len(coords) not in (2, 3):
        raise src.error(path, "a position is [lon, lat] or [lon, lat, alt]", len(coords))
    return [src.num(v, [*path, j]) for j, v in enumerate(coords)]


def _point_coords(src: JsonSource, geometry: dict[str, object] | None, path: Path,
                  *, need_alt: bool) -> tuple[float, float, float]:
    if geometry is None or geometry.get("type") != "Point":
        raise src.error(path, "must be a Point", None if geometry is None else geometry.get("type"))
    c = _position(src, geometry.get("coordinates"), [*path, "coordinates"])
    if need_alt and len(c) != 3:
        raise src.error([*path, "coordinates"], "needs [lon, lat, alt]", len(c))
    return c[1], c[0], c[2] if len(c) == 3 else 0.0


def _item(src: JsonSource, props: dict[str, object], geometry: dict[str, object] | None,
          fp: list[str | int]) -> MissionItem:
    pp: list[str | int] = [*fp, "properties"]
    command = src.int_(props.get("command"), [*pp, "command"], 0, 65535)
    frame = src.int_(props.get("frame", int(MavFrame.GLOBAL_RELATIVE_ALT)), [*pp, "frame"], 0, 255)
    params = src.arr(props.get("params", [0, 0, 0, 0]), [*pp, "params"], 4)
    p = [src.num(v, [*pp, "params", j], null_is_nan=True) for j, v in enumerate(params)]
    auto = src.bool_(props.get("autocontinue", True), [*pp, "autocontinue"])
    if geometry is not None:
        x, y, z = _point_coords(src, geometry, [*fp, "geometry"], need_alt=True)
    else:
        x, y, z = (src.num(props.get(k), [*pp, k], null_is_nan=True) for k in ("x", "y", "z"))
    return MissionItem(command=command, frame=frame, param1=p[0], param2=p[1], param3=p[2],
                       param4=p[3], x=x, y=y, z=z, autocontinue=auto)


def _polygon(src: JsonSource, props: dict[str, object], geometry: dict[str, object] | None,
             fp: list[str | int]) -> FencePolygon:
    gp: list[str | int] = [*fp, "geometry"]
    if geometry is None or geometry.get("type") != "Polygon":
        raise src.error(gp, "must be a Polygon", None if geometry is None else geometry.get("type"))
    rings = src.arr(geometry.get("coordinates"), [*gp, "coordinates"])
    if len(rings) != 1:
        raise src.error([*gp, "coordinates"], "a fence polygon has one ring (no holes)", len(rings))
    ring = [_position(src, c, [*gp, "coordinates", 0, j])
            for j, c in enumerate(src.arr(rings[0], [*gp, "coordinates", 0]))]
    if len(ring) >= 2 and ring[0] == ring[-1]:
        ring = ring[:-1]  # RFC 7946 closes rings; QGC does not
    return FencePolygon(
        inclusion=src.bool_(props.get("inclusion", True), [*fp, "properties", "inclusion"]),
        vertices_deg=tuple((c[1], c[0]) for c in ring),
    )

