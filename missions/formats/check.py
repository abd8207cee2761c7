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


def _latlon_problem(lat: float, lon: float) -> str | None:
    if not -90.0 <= lat <= 90.0:
        return "latitude must be within -90..90 degrees"
    if not -180.0 <= lon <= 180.0:
        return "longitude must be within -180..180 degrees"
    return None


def problems(doc: PlanDocument, *, file: str) -> list[MissionFormatError]:
    out: list[MissionFormatError] = []

    def add(line: int | None, field: str, problem: str, value: object = None) -> None:
        out.append(MissionFormatError(file=file, line=line, field=field, problem=problem, value=value))

    n = len(doc.items)
    for i, item in enumerate(doc.items):
        f = f"items[{i}]"
        if item.frame in GLOBAL_FRAMES | LOCAL_FRAMES and not (
            math.isfinite(item.x) and math.isfinite(item.y)
        ):
            add(doc.line_of(i), f"{f}.x/y", f"frame {item.frame} needs a position", (item.x, item.y))
        elif item.frame in GLOBAL_FRAMES and (msg := _latlon_problem(item.x, item.y)):
            add(doc.line_of(i), f"{f}.lat/lon", msg, (item.x, item.y))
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
            if math.isfinite(speed) and speed < 0 and speed not in (-1.0, -2.0):
                add(doc.line_of(i), f"{f}.param2", "speed must be >= 0, or -1 (no change) or -2 (default)", speed)
    for i, p in enumerate(doc.fence.polygons):
        if len(p.vertices_deg) < 3:
            add(None, f"fence.polygons[{i}]", "a polygon needs at least 3 vertices", len(p.vertices_deg))
        for j, (lat, lon) in enumerate(p.vertices_deg):
            if msg := _latlon_problem(lat, lon):
                add(None, f"fence.polygons[{i}][{j}]", msg, (lat, lon))
    for i, c in enumerate(doc.fence.circles):
        if msg := _latlon_problem(c.lat_deg, c.lon_deg):
            add(None, f"fence.circles[{i}]", msg, (c.lat_deg, c.lon_deg))
        if not c.radius_m > 0:
            add(None, f"fence.circles[{i}].radius_m", "must be > 0", c.radius_m)
    for i, r in enumerate(doc.rally):
        if msg := _latlon_problem(r.lat_deg, r.lon_deg):
            add(None, f"rally[{i}]", msg, (r.lat_deg, r.lon_deg))
    return out
