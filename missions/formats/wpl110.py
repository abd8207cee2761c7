"""QGC WPL 110 text (``.waypoints``), the format of Mission Planner, MAVProxy and pymavlink.

Line 0 is home; each line has exactly 12 tab-separated fields (index, current, frame, command,
param1-4, x/lat, y/lon, z/alt, autocontinue). Floats are written with ``repr``, the shortest text
that reads back as the same double, so nothing is lost; NaN is ``nan``, as mavwp writes it.
The file cannot carry a geofence, rally points, plan speeds or QGC complex items.
"""

from __future__ import annotations

import math

from missions.commands import GLOBAL_FRAMES, LOCAL_FRAMES, MavCmd, MavFrame
from missions.errors import MissionFormatError
from missions.formats.document import PlanDocument
from missions.formats.jsonloc import decode_text
from missions.items import Flavour
from missions.mission import GeoPoint, Mission, MissionItem

HEADER = "QGC WPL 110"
_COLUMNS = (
    "index", "current", "frame", "command", "param1", "param2", "param3", "param4",
    "x", "y", "z", "autocontinue",
)


def read(data: bytes | str, *, file: str, flavour: Flavour | None = None) -> PlanDocument:
    text = decode_text(data, file=file)
    lines = text.splitlines()
    if not lines or lines[0].strip() != HEADER:
        got = lines[0][:40] if lines else ""
        raise MissionFormatError(
            file=file, line=1, field="header", problem=f'the first line must be "{HEADER}"', value=got
        )
    home: GeoPoint | None = None
    items: list[MissionItem] = []
    item_lines: list[int] = []
    for lineno, line in enumerate(lines[1:], start=2):
        if not line.strip() or line.lstrip().startswith("#"):
            continue  # mavwp skips blank and comment lines too
        item = _parse_line(line.rstrip("\r\n"), lineno, len(items) + (home is not None), file)
        if home is None:
            home = _home(item, lineno, file)
        else:
            items.append(item)
            item_lines.append(lineno)
    if home is None:
        raise MissionFormatError(
            file=file, line=len(lines) or 1, field="home", problem="no line 0 (home) in the file"
        )

    def locate(index: int) -> int | None:
        return item_lines[index] if 0 <= index < len(item_lines) else None

    return PlanDocument(
        mission=Mission(items=tuple(items), home=home), flavour=flavour or Flavour.PX4,
        locate=locate,
    )


def _parse_line(line: str, lineno: int, expected_index: int, file: str) -> MissionItem:
    fields = line.split("\t")
    if len(fields) != 12:
        hint = " (fields must be separated by tabs)" if len(line.split()) == 12 else ""
        raise MissionFormatError(
            file=file, line=lineno, field="line",
            problem=f"needs exactly 12 tab-separated fields{hint}", value=len(fields),
        )
    ints = [_int(fields[i], _COLUMNS[i], lineno, file) for i in (0, 1, 2, 3, 11)]
    index, current, frame, command, auto = ints
    if index != expected_index:
        raise MissionFormatError(
            file=file, line=lineno, field="index", problem=f"must be {expected_index}", value=index
        )
    for value, name, hi in ((current, "current", 1), (auto, "autocontinue", 1),
                            (frame, "frame", 255), (command, "command", 65535)):
        if not 0 <= value <= hi:
            raise MissionFormatError(
                file=file, line=lineno, field=name, problem=f"must be in 0..{hi}", value=value
            )
    p = [_float(fields[i], _COLUMNS[i], lineno, file) for i in range(4, 11)]
    if frame in GLOBAL_FRAMES | LOCAL_FRAMES:
        for j, name in ((4, "x"), (5, "y")):
            if math.isnan(p[j]):
                raise MissionFormatError(
                    file=file, line=lineno, field=name,
                    problem="a positional frame needs a coordinate", value=fields[j + 4],
                )
    return MissionItem(
        command=command, frame=frame, param1=p[0], param2=p[1], param3=p[2], param4=p[3],
        x=p[4], y=p[5], z=p[6], autocontinue=bool(auto),
    )


def _int(text: str, name: str, lineno: int, file: str) -> int:
    try:
        return int(text.strip())
    except ValueError:
        raise MissionFormatError(
            file=file, line=lineno, field=name, problem="must be an integer", value=text
        ) from None


def _float(text: str, name: str, lineno: int, file: str) -> float:
    try:
        value = float(text.strip())
    except ValueError:
        value = math.inf
    if math.isinf(value):
        raise MissionFormatError(
            file=file, line=lineno, field=name, problem="must be a finite number or nan", value=text
        )
    return value


def _home(item: MissionItem, lineno: int, file: str) -> GeoPoint:
    try:
        return GeoPoint(lat_deg=item.x, lon_deg=item.y, alt_amsl_m=item.z)
    except ValueError as exc:
        raise MissionFormatError(
            file=file, line=lineno, field="home", problem=f"line 0 is home: {exc}",
            value=(item.x, item.y, item.z),
        ) from None


def _row(index: int, current: int, item: MissionItem) -> str:
    return "\t".join((
        str(index), str(current), str(int(item.frame)), str(int(item.command)),
        *(repr(float(v)) for v in item.params()), "1" if item.autocontinue else "0",
    ))


def dumps(doc: PlanDocument) -> str:
    """The file text; the document must have a home (callers supply one with --origin)."""
    home = doc.home
    if home is None:
        raise ValueError("a WPL 110 file starts with home: the mission has none")
    home_row = MissionItem(
        command=MavCmd.NAV_WAYPOINT, frame=MavFrame.GLOBAL,
        x=home.lat_deg, y=home.lon_deg, z=home.alt_amsl_m,
    )
    rows = [HEADER, _row(0, 1, home_row)]
    rows.extend(_row(i, 0, item) for i, item in enumerate(doc.items, start=1))
    return "\n".join(rows) + "\n"
