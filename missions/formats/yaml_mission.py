"""Our YAML mission: readable, hand-editable, and lossless for everything a .plan carries
except QGC complex items and QGC's UI keys. The schema is in docs/mission-formats.md.

Commands and frames are written by name when MavCmd/MavFrame know them and read by name or number.
Global frames use lat_deg/lon_deg/alt_m, other frames x/y/z. Floats are written with repr, so
they read back bit for bit; NaN is ``.nan``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Hashable

import yaml

from missions.bounded import MAX_INT_DIGITS, BoundedLoader, yaml_load, yaml_problem
from missions.commands import GLOBAL_FRAMES, MavCmd, MavFrame
from missions.errors import MissionFormatError, MissionsError
from missions.formats.document import Fence, FenceCircle, FencePolygon, PlanDocument, RallyPoint
from missions.formats.jsonloc import decode_text
from missions.items import Flavour
from missions.mission import GeoPoint, Mission, MissionItem

KIND = "mission"
_TOP_KEYS = frozenset({"kind", "version", "flavour", "home", "cruise_speed_m_s", "hover_speed_m_s",
                       "items", "fence", "rally"})
_GLOBAL_XYZ = ("lat_deg", "lon_deg", "alt_m")
_OTHER_XYZ = ("x", "y", "z")

_Dumper: type = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


class _Map(dict):  # type: ignore[type-arg]
    """A YAML mapping that remembers its line and the line of each key."""

    line: int
    key_lines: dict[object, int]


class _Seq(list):  # type: ignore[type-arg]
    line: int
    item_lines: list[int]


class _LineLoader(BoundedLoader):
    """The bounded safe loader (YAML 1.2 floats included), recording lines."""


def _construct_map(loader: yaml.SafeLoader, node: yaml.MappingNode) -> _Map:
    loader.flatten_mapping(node)
    out = _Map()
    out.line = node.start_mark.line + 1
    out.key_lines = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, Hashable):
            raise yaml.constructor.ConstructorError(
                None, None, "a mapping key must be a plain value", key_node.start_mark
            )
        out[key] = loader.construct_object(value_node, deep=True)
        out.key_lines[key] = key_node.start_mark.line + 1
    return out


def _construct_seq(loader: yaml.SafeLoader, node: yaml.SequenceNode) -> _Seq:
    out = _Seq(loader.construct_object(child, deep=True) for child in node.value)
    out.line = node.start_mark.line + 1
    out.item_lines = [child.start_mark.line + 1 for child in node.value]
    return out


_LineLoader.add_constructor("tag:yaml.org,2002:map", _construct_map)
_LineLoader.add_constructor("tag:yaml.org,2002:seq", _construct_seq)


class _Reader:
    def __init__(self, file: str) -> None:
        self.file = file

    def error(self, where: object, key: object, field: str, problem: str, value: object = None
              ) -> MissionFormatError:
        line = None
        if isinstance(where, _Map):
            line = where.key_lines.get(key, where.line)
        elif isinstance(where, _Seq):
            line = where.item_lines[key] if isinstance(key, int) and key < len(where) else where.line
        return MissionFormatError(file=self.file, line=line or 1, field=field, problem=problem,
                                  value=value)

    def map(self, value: object, parent: object, key: object, field: str,
            allowed: frozenset[str]) -> _Map:
        if not isinstance(value, _Map):
            raise self.error(parent, key, field, "must be a mapping", value)
        for k in value:
            if k not in allowed:
                raise self.error(value, k, f"{field}.{k}" if field else str(k),
                                 f"unknown key (expected one of {', '.join(sorted(allowed))})")
        return value

    def seq(self, value: object, parent: object, key: object, field: str) -> _Seq:
        if not isinstance(value, _Seq):
            raise self.error(parent, key, field, "must be a list", value)
        return value

    def num(self, value: object, parent: object, key: object, field: str,
            *, nan_ok: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            hint = " (write NaN as .nan)" if str(value).lower() == "nan" else ""
            raise self.error(parent, key, field, f"must be a number{hint}", value)
        out = float(value)
        if math.isinf(out) or (math.isnan(out) and not nan_ok):
            raise self.error(parent, key, field, "must be finite", value)
        return out

    def bool_(self, value: object, parent: object, key: object, field: str) -> bool:
        if not isinstance(value, bool):
            raise self.error(parent, key, field, "must be true or false", value)
        return value

    def enum(self, value: object, parent: object, key: object, field: str,
             enum: type[MavCmd] | type[MavFrame], prefix: str, hi: int) -> int:
        if isinstance(value, str):
            name = value.strip().upper().removeprefix(prefix)
            if name in enum.__members__:
                return int(enum[name])
            raise self.error(parent, key, field, f"unknown name (use a number or a {enum.__name__} name)", value)
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= hi:
            raise self.error(parent, key, field, f"must be a name or an integer in 0..{hi}", value)
        return value


_ITEMS_LINE = "items:"
# Integers longer than the bound fall back to PyYAML, whose bounded loader refuses them.
_FAST_SCALAR = re.compile(
    r"-?[0-9]+\.[0-9]+(?:e[-+][0-9]+)?|-?(?:0|[1-9][0-9]{0,%d})|\.nan|true|false|[A-Z][A-Z0-9_]*"
    % (MAX_INT_DIGITS - 1))
_FAST_KEY = re.compile(r"(- |  )([a-z_]+): (.*)")
_BOOL_WORDS = frozenset({"Y", "N", "YES", "NO", "ON", "OFF", "TRUE", "FALSE", "NULL"})


def _fast_scalar(text: str) -> object:
    """The value PyYAML gives for the few plain scalars our writer emits; KeyError otherwise."""
    if not _FAST_SCALAR.fullmatch(text) or text in _BOOL_WORDS:
        raise KeyError(text)
    if text[0] in "-0123456789":
        return float(text) if "." in text else int(text)
    if text == ".nan":
        return math.nan
    if text in ("true", "false"):
        return text == "true"
    return text


def _fast_items(lines: list[str], first: int) -> _Seq:
    """Parse the items block our writer emits, line by line; KeyError on anything else.

    PyYAML needs seconds for 10,000 items; this handles exactly the layout ``dumps`` writes
    (callers fall back to PyYAML for everything else), and yields the same values.
    """
    seq = _empty_seq(first)
    item: _Map | None = None
    for lineno, line in enumerate(lines, start=first + 1):
        m = _FAST_KEY.fullmatch(line)
        if m is None:
            raise KeyError(line)
        lead, key, raw = m.groups()
        if lead == "- ":
            item = _Map()
            item.line, item.key_lines = lineno, {}
            seq.append(item)
            seq.item_lines.append(lineno)
        if item is None or key in item:
            raise KeyError(line)
        if raw.startswith("[") and raw.endswith("]"):
            value: object = _Seq(_fast_scalar(v) for v in raw[1:-1].split(", "))
            value.line, value.item_lines = lineno, [lineno] * len(value)  # type: ignore[attr-defined]
        else:
            value = _fast_scalar(raw)
        item[key] = value
        item.key_lines[key] = lineno
    return seq


def _split_items(text: str) -> tuple[str, _Seq | None]:
    """The text with our items block blanked out (lines kept) and that block parsed, if it is ours."""
    lines = text.split("\n")
    try:
        start = lines.index(_ITEMS_LINE)
    except ValueError:
        return text, None
    end = start + 1
    while end < len(lines) and lines[end][:2] in ("- ", "  "):
        end += 1
    try:
        items = _fast_items(lines[start + 1 : end], start + 1)
    except KeyError:
        return text, None
    rest = [*lines[:start], "items: []", *([""] * (end - start - 1)), *lines[end:]]
    return "\n".join(rest), items


def read(data: bytes | str, *, file: str, flavour: Flavour | None = None,
         fast: bool = True) -> PlanDocument:
    """Parse our YAML mission; ``fast=False`` forces PyYAML for the items too (tests compare)."""
    text = decode_text(data, file=file)
    text, fast_items = _split_items(text) if fast else (text, None)
    try:
        root = yaml_load(text, file=file, loader=_LineLoader)
    except MissionsError:
        raise
    except yaml.MarkedYAMLError as exc:
        line, problem = yaml_problem(exc)
        field, _, what = problem.partition(": ")  # "invalid YAML", what the parser says
        raise MissionFormatError(file=file, line=line or 1, field=field, problem=what) from None
    except (yaml.YAMLError, ValueError, TypeError, OverflowError, RecursionError) as exc:
        raise MissionFormatError(file=file, line=1, field="yaml", problem=str(exc)[:80]) from None
    r = _Reader(file)
    top = r.map(root, None, None, "", _TOP_KEYS)
    if fast_items is not None:
        top["items"] = fast_items
    kind = top.get("kind", KIND)
    if kind != KIND:
        raise r.error(top, "kind", "kind", f'must be "{KIND}"', kind)
    if isinstance(top.get("version", 1), bool) or top.get("version", 1) != 1:
        raise r.error(top, "version", "version", "must be 1", top.get("version"))
    if flavour is None:
        raw = top.get("flavour", Flavour.PX4.value)
        if not isinstance(raw, str) or raw not in {f.value for f in Flavour}:
            raise r.error(top, "flavour", "flavour", "must be px4 or ardupilot", raw)
        flavour = Flavour(raw)
    home = _home(r, top)
    items_yaml = r.seq(top.get("items", _empty_seq(top.line)), top, "items", "items")
    items = tuple(_item(r, raw, items_yaml, i) for i, raw in enumerate(items_yaml))
    lines = list(items_yaml.item_lines)

    def locate(index: int) -> int | None:
        return lines[index] if 0 <= index < len(lines) else None

    return PlanDocument(
        mission=Mission(items=items, home=home), flavour=flavour,
        fence=_fence(r, top), rally=_rally(r, top),
        cruise_speed_m_s=r.num(top.get("cruise_speed_m_s", 15.0), top, "cruise_speed_m_s", "cruise_speed_m_s"),
        hover_speed_m_s=r.num(top.get("hover_speed_m_s", 5.0), top, "hover_speed_m_s", "hover_speed_m_s"),
        locate=locate,
    )


def top_level_kind(data: bytes | str) -> str | None:
    """The ``kind`` of a YAML document (mission, scenario, environment), or None if unreadable."""
    try:
        root = yaml_load(data, file="<kind>")
    except (yaml.YAMLError, MissionsError, ValueError, TypeError, OverflowError, RecursionError):
        return None
    kind = root.get("kind") if isinstance(root, dict) else None
    return kind if isinstance(kind, str) else None


def _empty_seq(line: int) -> _Seq:
    out = _Seq()
    out.line, out.item_lines = line, []
    return out


def _home(r: _Reader, top: _Map) -> GeoPoint | None:
    if top.get("home") is None:
        return None
    keys = ("lat_deg", "lon_deg", "alt_amsl_m")
    h = r.map(top["home"], top, "home", "home", frozenset(keys))
    for k in keys:
        if k not in h:
            raise r.error(h, None, f"home.{k}", "is required")
    vals = [r.num(h[k], h, k, f"home.{k}") for k in keys]
    try:
        return GeoPoint(lat_deg=vals[0], lon_deg=vals[1], alt_amsl_m=vals[2])
    except ValueError as exc:
        raise r.error(top, "home", "home", str(exc)) from None


_ITEM_KEYS = frozenset({"command", "frame", "params", "autocontinue", *_GLOBAL_XYZ, *_OTHER_XYZ})


def _item(r: _Reader, raw: object, parent: _Seq, i: int) -> MissionItem:
    f = f"items[{i}]"
    body = r.map(raw, parent, i, f, _ITEM_KEYS)
    if "command" not in body:
        raise r.error(body, None, f"{f}.command", "is required")
    command = r.enum(body["command"], body, "command", f"{f}.command", MavCmd, "MAV_CMD_", 65535)
    frame = r.enum(body.get("frame", int(MavFrame.GLOBAL_RELATIVE_ALT)), body, "frame",
                   f"{f}.frame", MavFrame, "MAV_FRAME_", 255)
    params = [0.0, 0.0, 0.0, 0.0]
    if "params" in body:
        seq = r.seq(body["params"], body, "params", f"{f}.params")
        if len(seq) != 4:
            raise r.error(body, "params", f"{f}.params", "must list param1-param4 (4 numbers)", len(seq))
        params = [r.num(v, seq, j, f"{f}.params[{j}]", nan_ok=True) for j, v in enumerate(seq)]
    use, avoid = (_GLOBAL_XYZ, _OTHER_XYZ) if frame in GLOBAL_FRAMES else (_OTHER_XYZ, _GLOBAL_XYZ)
    for k in avoid:
        if k in body:
            raise r.error(body, k, f"{f}.{k}", f"frame {frame} uses {'/'.join(use)}")
    xyz = [r.num(body.get(k, 0.0), body, k, f"{f}.{k}", nan_ok=True) for k in use]
    auto = r.bool_(body.get("autocontinue", True), body, "autocontinue", f"{f}.autocontinue")
    return MissionItem(command=command, frame=frame, param1=params[0], param2=params[1],
                       param3=params[2], param4=params[3], x=xyz[0], y=xyz[1], z=xyz[2],
                       autocontinue=auto)


def _fence(r: _Reader, top: _Map) -> Fence:
    if top.get("fence") is None:
        return Fence()
    fence = r.map(top["fence"], top, "fence", "fence", frozenset({"polygons", "circles"}))
    polygons = []
    seq = r.seq(fence.get("polygons", _empty_seq(fence.line)), fence, "polygons", "fence.polygons")
    for i, raw in enumerate(seq):
        f = f"fence.polygons[{i}]"
        body = r.map(raw, seq, i, f, frozenset({"inclusion", "vertices_deg"}))
        verts = r.seq(body.get("vertices_deg"), body, "vertices_deg", f"{f}.vertices_deg")
        pairs = []
        for j, v in enumerate(verts):
            pair = r.seq(v, verts, j, f"{f}.vertices_deg[{j}]")
            if len(pair) != 2:
                raise r.error(verts, j, f"{f}.vertices_deg[{j}]", "must be [lat, lon]", len(pair))
            pairs.append((r.num(pair[0], pair, 0, f"{f}.vertices_deg[{j}][0]"),
                          r.num(pair[1], pair, 1, f"{f}.vertices_deg[{j}][1]")))
        polygons.append(FencePolygon(
            inclusion=r.bool_(body.get("inclusion", True), body, "inclusion", f"{f}.inclusion"),
            vertices_deg=tuple(pairs),
        ))
    circles = []
    seq = r.seq(fence.get("circles", _empty_seq(fence.line)), fence, "circles", "fence.circles")
    keys = ("lat_deg", "lon_deg", "radius_m")
    for i, raw in enumerate(seq):
        f = f"fence.circles[{i}]"
        body = r.map(raw, seq, i, f, frozenset({"inclusion", *keys}))
        vals = [r.num(body.get(k), body, k, f"{f}.{k}") for k in keys]
        circles.append(FenceCircle(
            inclusion=r.bool_(body.get("inclusion", True), body, "inclusion", f"{f}.inclusion"),
            lat_deg=vals[0], lon_deg=vals[1], radius_m=vals[2],
        ))
    return Fence(polygons=tuple(polygons), circles=tuple(circles))


def _rally(r: _Reader, top: _Map) -> tuple[RallyPoint, ...]:
    if top.get("rally") is None:
        return ()
    seq = r.seq(top["rally"], top, "rally", "rally")
    keys = ("lat_deg", "lon_deg", "alt_rel_m")
    out = []
    for i, raw in enumerate(seq):
        body = r.map(raw, seq, i, f"rally[{i}]", frozenset(keys))
        vals = [r.num(body.get(k), body, k, f"rally[{i}].{k}") for k in keys]
        out.append(RallyPoint(lat_deg=vals[0], lon_deg=vals[1], alt_rel_m=vals[2]))
    return tuple(out)


def _name(value: int, enum: type[MavCmd] | type[MavFrame]) -> str | int:
    try:
        return enum(value).name
    except ValueError:
        return int(value)


def to_yaml_data(doc: PlanDocument) -> dict[str, object]:
    out: dict[str, object] = {"kind": KIND, "version": 1, "flavour": doc.flavour.value}
    if doc.home is not None:
        h = doc.home
        out["home"] = {"lat_deg": h.lat_deg, "lon_deg": h.lon_deg, "alt_amsl_m": h.alt_amsl_m}
    out["cruise_speed_m_s"] = doc.cruise_speed_m_s
    out["hover_speed_m_s"] = doc.hover_speed_m_s
    items = []
    for item in doc.items:
        keys = _GLOBAL_XYZ if item.frame in GLOBAL_FRAMES else _OTHER_XYZ
        body: dict[str, object] = {
            "command": _name(item.command, MavCmd), "frame": _name(item.frame, MavFrame),
            "params": [item.param1, item.param2, item.param3, item.param4],
            keys[0]: item.x, keys[1]: item.y, keys[2]: item.z,
        }
        if not item.autocontinue:
            body["autocontinue"] = False
        items.append(body)
    out["items"] = items
    if doc.fence:
        out["fence"] = {
            "polygons": [{"inclusion": p.inclusion, "vertices_deg": [list(v) for v in p.vertices_deg]}
                         for p in doc.fence.polygons],
            "circles": [{"inclusion": c.inclusion, "lat_deg": c.lat_deg, "lon_deg": c.lon_deg,
                         "radius_m": c.radius_m} for c in doc.fence.circles],
        }
    if doc.rally:
        out["rally"] = [{"lat_deg": p.lat_deg, "lon_deg": p.lon_deg, "alt_rel_m": p.alt_rel_m}
                        for p in doc.rally]
    return out


def _yfloat(value: float) -> str:
    """A float as PyYAML writes it (repr, .nan, and '.0' before an exponent so YAML 1.1 reads it)."""
    if math.isnan(value):
        return ".nan"
    text = repr(float(value))
    if "e" in text and "." not in text:
        text = text.replace("e", ".0e", 1)
    return text


def _yname(value: str | int) -> str:
    return str(value)  # MavCmd/MavFrame names are plain upper-case identifiers: safe unquoted


def dumps(doc: PlanDocument) -> str:
    """The YAML text, written directly: PyYAML's emitter takes seconds for 10,000 items."""
    data = to_yaml_data(doc)
    out = ["# uav-replan mission (schema: docs/mission-formats.md)",
           f"kind: {KIND}", "version: 1", f"flavour: {doc.flavour.value}"]
    if doc.home is not None:
        h = doc.home
        out.append(f"home: {{lat_deg: {_yfloat(h.lat_deg)}, lon_deg: {_yfloat(h.lon_deg)}, "
                   f"alt_amsl_m: {_yfloat(h.alt_amsl_m)}}}")
    out.append(f"cruise_speed_m_s: {_yfloat(doc.cruise_speed_m_s)}")
    out.append(f"hover_speed_m_s: {_yfloat(doc.hover_speed_m_s)}")
    out.append("items:" if doc.items else "items: []")
    for item in doc.items:
        keys = _GLOBAL_XYZ if item.frame in GLOBAL_FRAMES else _OTHER_XYZ
        params = ", ".join(_yfloat(v) for v in (item.param1, item.param2, item.param3, item.param4))
        out.append(f"- command: {_yname(_name(item.command, MavCmd))}")
        out.append(f"  frame: {_yname(_name(item.frame, MavFrame))}")
        out.append(f"  params: [{params}]")
        out.append(f"  {keys[0]}: {_yfloat(item.x)}")
        out.append(f"  {keys[1]}: {_yfloat(item.y)}")
        out.append(f"  {keys[2]}: {_yfloat(item.z)}")
        if not item.autocontinue:
            out.append("  autocontinue: false")
    rest = {k: data[k] for k in ("fence", "rally") if k in data}
    tail = yaml.dump(rest, Dumper=_Dumper, sort_keys=False, default_flow_style=None, width=100) if rest else ""
    return "\n".join(out) + "\n" + tail
