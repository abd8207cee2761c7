"""The problems that make a well-formed file an unflyable or unwritable mission.

Readers reject what they cannot parse; these checks find what parses but is wrong (a latitude of
95, a DO_JUMP to nowhere). ``missions validate`` lists them and ``missions convert`` refuses them,
so no writer ever produces a file its own reader would refuse.
"""

from __future__ import annotations

import math

from missions.commands import GLOBAL_FRAMES, LOCAL_FRAMES, MavCmd
from missions.errors import MissionFormatError
from missions.formats.document import PlanDocument


# Physical bounds of a mission file's numbers (docs/reliability.md lists them).
MAX_SPEED_M_S = 100.0  # plan cruise/hover speeds and DO_CHANGE_SPEED
ALT_RANGE_M = (-500.0, 9000.0)  # any altitude: home AMSL, items (AMSL, relative, terrain), rally
LOCAL_XY_LIMIT_M = 200_000.0  # MISSION_ITEM_INT carries local x/y as int32 of 1e-4 m
LOCAL_Z_LIMIT_M = 10_000.0
MAX_HOLD_S = 86_400.0  # NAV_WAYPOINT hold, NAV_LOITER_TIME time: one day
MAX_FENCE_RADIUS_M = 100_000.0
FLOAT32_MAX = 3.4028234663852886e38  # params travel as float32: beyond this they become inf
INT32_RANGE = (-(2**31), 2**31 - 1)  # x/y of other frames travel as raw int32
_HOLD_COMMANDS = frozenset({MavCmd.NAV_WAYPOINT, MavCmd.NAV_LOITER_TIME})


def _within(value: float, lo: float, hi: float) -> bool:
    return not math.isfinite(value) or lo <= value <= hi


def _altitude_problem(value: float) -> str | None:
    lo, hi = ALT_RANGE_M
    return None if _within(value, lo, hi) else f"altitude must be within {lo:g}..{hi:g} m"


def _speed_problem(value: float) -> str | None:
    if math.isfinite(value) and 0 < value <= MAX_SPEED_M_S:
        return None
    return f"speed must be > 0 and <= {MAX_SPEED_M_S:g} m/s"


def _latlon_problem(lat: float, lon: float) -> str | None:
    if not -90.0 <= lat <= 90.0:
        return "latitude must be within -90..90 degrees"
    if not -180.0 <= lon <= 180.0:
        return "longitude must be within -180..180 degrees"
    return None


def problems(doc: PlanDocument, *, file: str, allow_empty: bool = False
             ) -> list[MissionFormatError]:
    """Everything wrong with a parsed document; an empty mission is one unless ``allow_empty``."""
    out: list[MissionFormatError] = []

    def add(line: int | None, field: str, problem: str, value: object = None) -> None:
        out.append(MissionFormatError(file=file, line=line, field=field, problem=problem, value=value))

    if not doc.items and not allow_empty:
        add(None, "items", "the mission has no items (nothing this format reads as a mission "
            "item; pass --allow-empty to accept an empty mission)", 0)
    for name, speed in (("cruise_speed_m_s", doc.cruise_speed_m_s),
                        ("hover_speed_m_s", doc.hover_speed_m_s)):
        if msg := _speed_problem(speed):
            add(None, name, msg, speed)
    if doc.home is not None and (msg := _altitude_problem(doc.home.alt_amsl_m)):
        add(None, "home.alt_amsl_m", msg, doc.home.alt_amsl_m)
    n = len(doc.items)
    for i, item in enumerate(doc.items):
        f = f"items[{i}]"
        for k, p in enumerate((item.param1, item.param2, item.param3, item.param4), start=1):
            if not _within(p, -FLOAT32_MAX, FLOAT32_MAX):
                add(doc.line_of(i), f"{f}.param{k}", "must fit a float32 (|value| <= 3.4e38)", p)
        if item.frame in GLOBAL_FRAMES | LOCAL_FRAMES and not (
            math.isfinite(item.x) and math.isfinite(item.y)
        ):
            add(doc.line_of(i), f"{f}.x/y", f"frame {item.frame} needs a position", (item.x, item.y))
        elif item.frame in GLOBAL_FRAMES and (msg := _latlon_problem(item.x, item.y)):
            add(doc.line_of(i), f"{f}.lat/lon", msg, (item.x, item.y))
        for field, msg, value in _xyz_problems(item.frame, item.x, item.y, item.z):
            add(doc.line_of(i), f"{f}.{field}", msg, value)
        if item.command in _HOLD_COMMANDS and not _within(item.param1, 0.0, MAX_HOLD_S):
            add(doc.line_of(i), f"{f}.param1", f"hold time must be within 0..{MAX_HOLD_S:g} s",
                item.param1)
        if item.command == MavCmd.DO_JUMP and i not in doc.raw_jumps:
            target, repeat = item.param1, item.param2
            if not (math.isfinite(target) and target == int(target) and 1 <= target <= n):
                add(doc.line_of(i), f"{f}.param1", f"DO_JUMP target must be an item number 1..{n}", target)
            elif int(target) == i + 1:
                add(doc.line_of(i), f"{f}.param1", "DO_JUMP must not jump to itself", target)
            if not (math.isfinite(repeat) and repeat == int(repeat) and repeat >= -1):
                add(doc.line_of(i), f"{f}.param2", "DO_JUMP repeat count must be an integer >= -1", repeat)
        if item.command == MavCmd.DO_CHANGE_SPEED:
            speed = item.param2
            if math.isfinite(speed) and (speed > MAX_SPEED_M_S
                                         or (speed < 0 and speed not in (-1.0, -2.0))):
                add(doc.line_of(i), f"{f}.param2",
                    f"speed must be within 0..{MAX_SPEED_M_S:g} m/s, or -1 (no change) or -2 "
                    "(default)", speed)
    for i, p in enumerate(doc.fence.polygons):
        if len(p.vertices_deg) < 3:
            add(None, f"fence.polygons[{i}]", "a polygon needs at least 3 vertices", len(p.vertices_deg))
        for j, (lat, lon) in enumerate(p.vertices_deg):
            if msg := _latlon_problem(lat, lon):
                add(None, f"fence.polygons[{i}][{j}]", msg, (lat, lon))
    for i, c in enumerate(doc.fence.circles):
        if msg := _latlon_problem(c.lat_deg, c.lon_deg):
            add(None, f"fence.circles[{i}]", msg, (c.lat_deg, c.lon_deg))
        if not 0 < c.radius_m <= MAX_FENCE_RADIUS_M:
            add(None, f"fence.circles[{i}].radius_m",
                f"must be > 0 and <= {MAX_FENCE_RADIUS_M:g} m", c.radius_m)
    for i, r in enumerate(doc.rally):
        if msg := _latlon_problem(r.lat_deg, r.lon_deg):
            add(None, f"rally[{i}]", msg, (r.lat_deg, r.lon_deg))
        if msg := _altitude_problem(r.alt_rel_m):
            add(None, f"rally[{i}].alt_rel_m", msg, r.alt_rel_m)
    return out


def _xyz_problems(frame: int, x: float, y: float, z: float) -> list[tuple[str, str, float]]:
    """Range problems of an item's x/y/z in the units of its frame (NaN is left to the callers)."""
    if frame in GLOBAL_FRAMES:
        msg = _altitude_problem(z)
        return [] if msg is None else [("alt", msg, z)]
    if frame in LOCAL_FRAMES:
        lim, zlim = LOCAL_XY_LIMIT_M, LOCAL_Z_LIMIT_M
        found = [(k, f"must be within -{lim:g}..{lim:g} m", v) for k, v in (("x", x), ("y", y))
                 if not _within(v, -lim, lim)]
        return found + ([("z", f"must be within -{zlim:g}..{zlim:g} m", z)]
                        if not _within(z, -zlim, zlim) else [])
    lo, hi = INT32_RANGE
    found = [(k, f"must fit an int32 ({lo}..{hi})", v) for k, v in (("x", x), ("y", y))
             if not _within(v, lo, hi)]
    return found + ([("z", "must fit a float32 (|value| <= 3.4e38)", z)]
                    if not _within(z, -FLOAT32_MAX, FLOAT32_MAX) else [])
