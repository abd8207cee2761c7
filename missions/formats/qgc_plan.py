"""QGroundControl ``.plan`` files (JSON): simple items, geofence, rally points, complex items kept.

NaN params are ``null`` in the file. DO_JUMP param1 names the target's ``doJumpId``; in the
document it is the target's 1-based item number (see PlanDocument), so the two are mapped here.
Keys this module does not interpret are kept verbatim in ``plan_extras``/``item_extras`` and
written back, so a .plan -> .plan conversion keeps everything.
"""

from __future__ import annotations

import json
import math
import uuid

from missions.commands import MavCmd
from missions.formats.document import (
    ComplexItem, Fence, FenceCircle, FencePolygon, PlanDocument, RallyPoint,
)
from missions.formats.jsonloc import JsonSource, Path
from missions.items import Flavour
from missions.mission import GeoPoint, Mission, MissionItem

FIRMWARE_TYPE = {Flavour.PX4: 12, Flavour.ARDUPILOT: 3}
_SIMPLE_KEYS = frozenset({"type", "command", "frame", "params", "autoContinue"})
_MISSION_DEFAULTS: dict[str, object] = {"version": 2, "vehicleType": 2, "globalPlanAltitudeMode": 1}


def flavour_of_firmware(firmware_type: object) -> Flavour:
    return Flavour.ARDUPILOT if firmware_type == FIRMWARE_TYPE[Flavour.ARDUPILOT] else Flavour.PX4


def read(data: bytes | str, *, file: str, flavour: Flavour | None = None) -> PlanDocument:
    src = JsonSource(data, file=file)
    top = dict(src.obj(src.root, []))
    if top.get("fileType") != "Plan":
        raise src.error(["fileType"], 'must be "Plan"', top.get("fileType"))
    del top["fileType"]
    src.int_(top.get("version"), ["version"], 1, 1)
    if "mission" not in top:
        raise src.error([], "a plan needs a mission object")
    mission = dict(src.obj(top.pop("mission"), ["mission"]))
    fence_json = dict(src.obj(top.pop("geoFence", {}), ["geoFence"]))
    rally_json = dict(src.obj(top.pop("rallyPoints", {}), ["rallyPoints"]))

    home = _home(src, mission.pop("plannedHomePosition", None))
    items_json = src.arr(mission.pop("items", None), ["mission", "items"])
    cruise = src.num(mission.pop("cruiseSpeed", 15.0), ["mission", "cruiseSpeed"])
    hover = src.num(mission.pop("hoverSpeed", 5.0), ["mission", "hoverSpeed"])
    if flavour is None:
        flavour = flavour_of_firmware(mission.get("firmwareType"))

    items: list[MissionItem] = []
    extras: list[dict[str, object]] = []
    json_index: list[int] = []
    complex_items: list[ComplexItem] = []
    for i, raw in enumerate(items_json):
        path: list[str | int] = ["mission", "items", i]
        body = src.obj(raw, path)
        kind = body.get("type")
        if kind == "ComplexItem":
            src.plain(body, path)
            complex_items.append(ComplexItem(index=len(items), body=body))
            continue
        if kind != "SimpleItem":
            raise src.error([*path, "type"], 'must be "SimpleItem" or "ComplexItem"', kind)
        items.append(_simple_item(src, body, path))
        if "doJumpId" in body:
            src.int_(body["doJumpId"], [*path, "doJumpId"], 0, 2**31 - 1)
        extras.append({k: src.plain(v, [*path, k]) for k, v in body.items() if k not in _SIMPLE_KEYS})
        json_index.append(i)
    items, raw_jumps = _jumps_from_ids(src, items, extras, json_index, bool(complex_items))

    plan_extras: dict[str, object] = {
        "plan": src.plain(top, []),
        "mission": src.plain(mission, ["mission"]),
    }
    fence = _fence(src, fence_json)
    rally = _rally(src, rally_json)
    plan_extras["geoFence"] = src.plain(fence_json, ["geoFence"])
    plan_extras["rallyPoints"] = src.plain(rally_json, ["rallyPoints"])

    def locate(index: int) -> int | None:
        if not 0 <= index < len(json_index):
            return None
        return src.locator.line(["mission", "items", json_index[index]])

    return PlanDocument(
        mission=Mission(items=tuple(items), home=home), flavour=flavour, fence=fence,
        rally=rally, cruise_speed_m_s=cruise, hover_speed_m_s=hover,
        complex_items=tuple(complex_items), item_extras=tuple(extras), plan_extras=plan_extras,
        raw_jumps=raw_jumps, locate=locate,
    )


def _home(src: JsonSource, raw: object) -> GeoPoint | None:
    path: Path = ["mission", "plannedHomePosition"]
    if raw is None:
        return None
    vals = [src.num(v, [*path, i]) for i, v in enumerate(src.arr(raw, path, 3))]
    try:
        return GeoPoint(lat_deg=vals[0], lon_deg=vals[1], alt_amsl_m=vals[2])
    except ValueError as exc:
        raise src.error(path, str(exc), vals) from None


def _simple_item(src: JsonSource, body: dict[str, object], path: list[str | int]) -> MissionItem:
    command = src.int_(body.get("command"), [*path, "command"], 0, 65535)
    frame = src.int_(body.get("frame"), [*path, "frame"], 0, 255)
    params_json = src.arr(body.get("params"), [*path, "params"], 7)
    p = [src.num(v, [*path, "params", j], null_is_nan=True) for j, v in enumerate(params_json)]
    auto = src.bool_(body.get("autoContinue", True), [*path, "autoContinue"])
    return MissionItem(
        command=command, frame=frame, param1=p[0], param2=p[1], param3=p[2], param4=p[3],
        x=p[4], y=p[5], z=p[6], autocontinue=auto,
    )


def _jumps_from_ids(
    src: JsonSource, items: list[MissionItem], extras: list[dict[str, object]],
    json_index: list[int], has_complex: bool,
) -> tuple[list[MissionItem], frozenset[int]]:
    """Rewrite DO_JUMP targets from doJumpId to 1-based item numbers."""
    ids: dict[object, int] = {}
    for k, ex in enumerate(extras):
        if "doJumpId" in ex:
            ids.setdefault(ex["doJumpId"], k)
    raw: set[int] = set()
    out = list(items)
    for k, item in enumerate(items):
        if item.command != MavCmd.DO_JUMP or not ids:
            continue
        target = item.param1
        found = ids.get(int(target)) if math.isfinite(target) and target == int(target) else None
        if found is not None:
            out[k] = _with_param1(item, float(found + 1))
        elif has_complex:
            raw.add(k)  # it may point into a complex item, whose inner numbering QGC owns
        else:
            path = ["mission", "items", json_index[k], "params", 0]
            raise src.error(path, "DO_JUMP target is no item's doJumpId", target)
    return out, frozenset(raw)


def _with_param1(item: MissionItem, value: float) -> MissionItem:
    return MissionItem(
        command=item.command, frame=item.frame, param1=value, param2=item.param2,
        param3=item.param3, param4=item.param4, x=item.x, y=item.y, z=item.z,
        autocontinue=item.autocontinue,
    )


def _latlon(src: JsonSource, raw: object, path: Path, n: int = 2) -> list[float]:
    return [src.num(v, [*path, i]) for i, v in enumerate(src.arr(raw, path, n))]


def _fence(src: JsonSource, fence_json: dict[str, object]) -> Fence:
    polygons: list[FencePolygon] = []
    for i, raw in enumerate(src.arr(fence_json.pop("polygons", []), ["geoFence", "polygons"])):
        path: list[str | int] = ["geoFence", "polygons", i]
        body = src.obj(raw, path)
        verts = src.arr(body.get("polygon"), [*path, "polygon"])
        polygons.append(FencePolygon(
            inclusion=src.bool_(body.get("inclusion", True), [*path, "inclusion"]),
            vertices_deg=tuple(
                tuple(_latlon(src, v, [*path, "polygon", j])) for j, v in enumerate(verts)  # type: ignore[misc]
            ),
            version=src.int_(body.get("version", 1), [*path, "version"], 0, 2**31),
        ))
    circles: list[FenceCircle] = []
    for i, raw in enumerate(src.arr(fence_json.pop("circles", []), ["geoFence", "circles"])):
        path = ["geoFence", "circles", i]
        body = src.obj(raw, path)
        circle = src.obj(body.get("circle"), [*path, "circle"])
        lat, lon = _latlon(src, circle.get("center"), [*path, "circle", "center"])
        circles.append(FenceCircle(
            inclusion=src.bool_(body.get("inclusion", True), [*path, "inclusion"]),
            lat_deg=lat, lon_deg=lon,
            radius_m=src.num(circle.get("radius"), [*path, "circle", "radius"]),
            version=src.int_(body.get("version", 1), [*path, "version"], 0, 2**31),
        ))
    return Fence(polygons=tuple(polygons), circles=tuple(circles))


def _rally(src: JsonSource, rally_json: dict[str, object]) -> tuple[RallyPoint, ...]:
    points = src.arr(rally_json.pop("points", []), ["rallyPoints", "points"])
    out = []
    for i, raw in enumerate(points):
        lat, lon, alt = _latlon(src, raw, ["rallyPoints", "points", i], 3)
        out.append(RallyPoint(lat_deg=lat, lon_deg=lon, alt_rel_m=alt))
    return tuple(out)


def _json_num(value: float) -> float | None:
    return value if math.isfinite(value) else None


def to_json(doc: PlanDocument) -> dict[str, object]:
    """The plan as a JSON-ready dict (the inverse of ``read``)."""
    ex = doc.plan_extras
    mission_ex = dict(ex.get("mission", {}))  # type: ignore[call-overload]
    firmware = mission_ex.get("firmwareType")
    if firmware is None or flavour_of_firmware(firmware) is not doc.flavour:
        firmware = FIRMWARE_TYPE[doc.flavour]
    home = doc.home
    mission: dict[str, object] = {**_MISSION_DEFAULTS, **mission_ex}
    mission.update(
        firmwareType=firmware, cruiseSpeed=doc.cruise_speed_m_s, hoverSpeed=doc.hover_speed_m_s,
        plannedHomePosition=None if home is None else [home.lat_deg, home.lon_deg, home.alt_amsl_m],
        items=_items_json(doc),
    )
    fence: dict[str, object] = {"version": 2, **ex.get("geoFence", {})}  # type: ignore[dict-item]
    fence["polygons"] = [
        {"inclusion": p.inclusion, "polygon": [list(v) for v in p.vertices_deg], "version": p.version}
        for p in doc.fence.polygons
    ]
    fence["circles"] = [
        {"circle": {"center": [c.lat_deg, c.lon_deg], "radius": c.radius_m},
         "inclusion": c.inclusion, "version": c.version}
        for c in doc.fence.circles
    ]
    rally: dict[str, object] = {"version": 2, **ex.get("rallyPoints", {})}  # type: ignore[dict-item]
    rally["points"] = [[r.lat_deg, r.lon_deg, r.alt_rel_m] for r in doc.rally]
    top: dict[str, object] = {"fileType": "Plan", "groundStation": "QGroundControl"}
    top.update(ex.get("plan", {}))  # type: ignore[call-overload]
    top.update(version=1, mission=mission, geoFence=fence, rallyPoints=rally)
    return top


def _items_json(doc: PlanDocument) -> list[object]:
    items = doc.items
    jump_ids = [
        doc.item_extras[k].get("doJumpId", k + 1) if k < len(doc.item_extras) else k + 1
        for k in range(len(items))
    ]
    simple: list[dict[str, object]] = []
    for k, item in enumerate(items):
        p1 = item.param1
        if item.command == MavCmd.DO_JUMP and k not in doc.raw_jumps and math.isfinite(p1):
            target = int(p1) - 1
            if p1 == int(p1) and 0 <= target < len(items):
                p1 = jump_ids[target]  # type: ignore[assignment]
        body: dict[str, object] = {
            "autoContinue": item.autocontinue, "command": int(item.command),
            "doJumpId": jump_ids[k], "frame": int(item.frame),
            "params": [_json_num(v) for v in (p1, *item.params()[1:])],
            "type": "SimpleItem",
        }
        if k < len(doc.item_extras):
            body.update(doc.item_extras[k])
        simple.append(body)
    out: list[object] = []
    pending = sorted(doc.complex_items, key=lambda c: c.index)
    j = 0
    for k, body in enumerate(simple):
        while j < len(pending) and pending[j].index <= k:
            out.append(pending[j].body)
            j += 1
        out.append(body)
    out.extend(c.body for c in pending[j:])
    return out


def dumps(doc: PlanDocument) -> str:
    """Indented like QGC, but one item per line: the indenting encoder is pure Python and slow."""
    top = to_json(doc)
    mission = top["mission"]
    items = mission["items"]  # type: ignore[index]
    marker = f"items-{uuid.uuid4().hex}"
    mission["items"] = marker  # type: ignore[index]
    text = json.dumps(top, indent=4, allow_nan=False)
    rows = ",\n".join(" " * 12 + json.dumps(item, allow_nan=False) for item in items)
    block = f"[\n{rows}\n        ]" if items else "[]"
    return text.replace(json.dumps(marker), block, 1) + "\n"
