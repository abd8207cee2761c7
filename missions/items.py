"""Mission <-> MISSION_ITEM_INT rows, per autopilot flavour, and the CRC32 of a mission as uploaded.

This is the one place that knows the wire encoding of an item: degE7 for global frames, metres
x 1e4 for local frames, float32 params. PX4 numbers the first item seq 0; ArduPilot keeps home in
seq 0 and the first item at seq 1.
"""

from __future__ import annotations

import math
import struct
import zlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from missions.commands import GLOBAL_FRAMES, LOCAL_FRAMES, MavCmd, MavFrame, MissionType
from missions.flavour import Flavour as Flavour  # re-exported: callers import it from here
from missions.mission import GeoPoint, Mission, MissionItem
from missions.stored import ARDUPILOT_LOCATION_COMMANDS, ardupilot_altitude, canonical_rows

INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1


@dataclass(frozen=True, slots=True, kw_only=True)
class ItemRow:
    """The fields of one MISSION_ITEM_INT, exactly as they go on the wire (floats are float32)."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int = MissionType.MISSION

    def same_content(self, other: ItemRow) -> bool:
        """Equality that treats NaN as equal to NaN (bit-level float32 compare), ignoring current."""
        return _row_key(self) == _row_key(other)


def f32(value: float) -> float:
    """Round a Python float to the float32 the wire carries (NaN stays NaN)."""
    return float(np.float32(value))


def _scale_xy(value: float, frame: int, field: str) -> int:
    if frame in GLOBAL_FRAMES:
        scaled = round(value * 1e7)
    elif frame in LOCAL_FRAMES:
        scaled = round(value * 1e4)
    else:
        scaled = 0 if not math.isfinite(value) else round(value)
    if not INT32_MIN <= scaled <= INT32_MAX:
        raise ValueError(f"{field}={value!r} does not fit MISSION_ITEM_INT for frame {frame}")
    return int(scaled)


def _unscale_xy(value: int, frame: int) -> float:
    if frame in GLOBAL_FRAMES:
        return value / 1e7
    if frame in LOCAL_FRAMES:
        return value / 1e4
    return float(value)


def item_to_row(item: MissionItem, *, seq: int, mission_type: int = MissionType.MISSION) -> ItemRow:
    if not math.isfinite(item.x) and item.frame in GLOBAL_FRAMES | LOCAL_FRAMES:
        raise ValueError(f"item {seq}: x is not finite ({item.x!r}) in a positional frame")
    if not math.isfinite(item.y) and item.frame in GLOBAL_FRAMES | LOCAL_FRAMES:
        raise ValueError(f"item {seq}: y is not finite ({item.y!r}) in a positional frame")
    return ItemRow(
        seq=seq, frame=int(item.frame), command=int(item.command), current=1 if seq == 0 else 0,
        autocontinue=1 if item.autocontinue else 0,
        param1=f32(item.param1), param2=f32(item.param2), param3=f32(item.param3),
        param4=f32(item.param4),
        x=_scale_xy(item.x, item.frame, "x"), y=_scale_xy(item.y, item.frame, "y"),
        z=f32(item.z), mission_type=int(mission_type),
    )


def row_to_item(row: ItemRow) -> MissionItem:
    return MissionItem(
        command=row.command, frame=row.frame,
        param1=row.param1, param2=row.param2, param3=row.param3, param4=row.param4,
        x=_unscale_xy(row.x, row.frame), y=_unscale_xy(row.y, row.frame), z=row.z,
        autocontinue=bool(row.autocontinue),
    )


def home_item(home: GeoPoint) -> MissionItem:
    """ArduPilot's seq 0: a NAV_WAYPOINT in MAV_FRAME_GLOBAL at home, altitude AMSL."""
    return MissionItem(
        command=MavCmd.NAV_WAYPOINT, frame=MavFrame.GLOBAL,
        x=home.lat_deg, y=home.lon_deg, z=home.alt_amsl_m,
    )


def _shift_jumps(items: list[MissionItem], by: int) -> list[MissionItem]:
    """DO_JUMP targets: the model numbers items from 1 (home 0, as files do); PX4 seqs from 0."""
    from dataclasses import replace

    return [replace(it, param1=it.param1 + by) if it.command == MavCmd.DO_JUMP
            and math.isfinite(it.param1) else it for it in items]


def _for_ardupilot(item: MissionItem) -> MissionItem:
    """ArduPilot stores whole centimetres by truncation: send an altitude that keeps its own."""
    from dataclasses import replace

    if item.command in ARDUPILOT_LOCATION_COMMANDS and item.frame in GLOBAL_FRAMES:
        return replace(item, z=ardupilot_altitude(item.z))
    return item


def mission_to_rows(mission: Mission, flavour: Flavour | str = Flavour.PX4) -> list[ItemRow]:
    """The rows to upload. ArduPilot needs a home (seq 0); an empty mission is no rows.

    In a Mission, DO_JUMP param1 is the 1-based number of the target item (home = 0), the
    convention of .plan doJumpId and .waypoints; on the wire that is ArduPilot's seq and PX4's
    seq + 1.
    """
    flavour = Flavour(flavour)
    items = list(mission.items)
    if flavour is Flavour.PX4 and mission.mission_type == MissionType.MISSION:
        items = _shift_jumps(items, -1)
    if flavour is Flavour.ARDUPILOT and mission.mission_type == MissionType.MISSION:
        if mission.home is None:
            raise ValueError("the ArduPilot flavour keeps home at seq 0: the mission needs a home")
        items.insert(0, home_item(mission.home))
    if flavour is Flavour.ARDUPILOT:
        items = [_for_ardupilot(it) for it in items]
    return [item_to_row(it, seq=i, mission_type=mission.mission_type) for i, it in enumerate(items)]


def rows_to_mission(
    rows: list[ItemRow], flavour: Flavour | str = Flavour.PX4,
    mission_type: MissionType = MissionType.MISSION,
) -> Mission:
    """The mission a list of downloaded rows describes (ArduPilot: row 0 becomes the home)."""
    flavour = Flavour(flavour)
    ordered = sorted(rows, key=lambda r: r.seq)
    if [r.seq for r in ordered] != list(range(len(ordered))):
        raise ValueError(f"rows are not numbered 0..{len(ordered) - 1}: {[r.seq for r in ordered]}")
    home = None
    if flavour is Flavour.ARDUPILOT and mission_type == MissionType.MISSION and ordered:
        h = row_to_item(ordered[0])
        home = GeoPoint(lat_deg=h.x, lon_deg=h.y, alt_amsl_m=h.z)
        ordered = ordered[1:]
    items = [row_to_item(r) for r in ordered]
    if flavour is Flavour.PX4 and mission_type == MissionType.MISSION:
        items = _shift_jumps(items, +1)
    return Mission(items=tuple(items), home=home, mission_type=mission_type)


_ROW_STRUCT = struct.Struct("<HBHBffffiifB")


def _row_key(row: ItemRow) -> bytes:
    return _ROW_STRUCT.pack(
        row.seq, row.frame, row.command, row.autocontinue,
        row.param1, row.param2, row.param3, row.param4, row.x, row.y, row.z, row.mission_type,
    )


def same_mission(a: Sequence[ItemRow], b: Sequence[ItemRow], flavour: Flavour | str) -> bool:
    """True when an autopilot of ``flavour`` keeps the same mission for both lists of rows."""
    flavour = Flavour(flavour)
    return canonical_rows(list(a), flavour.value) == canonical_rows(list(b), flavour.value)


def rows_crc32(rows: Sequence[ItemRow], flavour: Flavour | str) -> int:
    """CRC32 (zlib) of what an autopilot of ``flavour`` keeps of the rows, in seq order.

    Each row contributes the UTF-8 ``repr`` of its canonical form (``missions.stored``): the
    command, frame class, position as int 1e-7 degrees, altitude in cm and the params that
    flavour stores. ``current`` is left out because the vehicle moves it as it flies. The GCS
    computes it over the rows it uploads and the agent over the rows it downloads; both agree
    whenever the autopilot kept the mission.
    """
    crc = 0
    for key in canonical_rows(list(rows), Flavour(flavour).value):
        crc = zlib.crc32(repr(key).encode(), crc)
    return crc & 0xFFFFFFFF
