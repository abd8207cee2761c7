"""What an autopilot keeps of a mission item, and the canonical form that integrity checks compare.

Real autopilots do not store MISSION_ITEM_INT rows verbatim. ArduPilot (AP_Mission) keeps home in
row 0 and overwrites it with the vehicle's home, keeps only the params a command uses (a copter
waypoint's hold time as a whole number of seconds), stores altitude as whole centimetres
(truncated) and answers with the non-_INT frame numbers. PX4 (mavlink_mission) keeps the params
its navigator uses as floats, the yaw as radians wrapped to [0, 2 pi), and answers with the _INT
frame numbers. A readback compared bit for bit with what was sent therefore always differs.

``canonical_rows`` reduces rows to what a flavour keeps: the command, the frame class, positions
as int 1e-7 degrees, altitude to the centimetre, and only the params that flavour stores for that
command, each at the precision it stores it. A changed item still shows wherever the flavour
keeps the change. ``stored_row`` is the other half: the row such an autopilot answers on
readback, which the simulator serves so that every test meets the same loss as a real vehicle.

Uploads to ArduPilot put each altitude a quarter centimetre past its centimetre, away from zero
(``ardupilot_altitude``), so ArduPilot's truncation keeps exactly that centimetre.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from missions.commands import GLOBAL_FRAMES, MavCmd, MavFrame

if TYPE_CHECKING:  # missions.items imports this module
    from missions.items import ItemRow

Quantiser = Callable[[float], float]

_FRAME_CLASS: Mapping[int, int] = {
    MavFrame.GLOBAL: MavFrame.GLOBAL, MavFrame.GLOBAL_INT: MavFrame.GLOBAL,
    MavFrame.GLOBAL_RELATIVE_ALT: MavFrame.GLOBAL_RELATIVE_ALT,
    MavFrame.GLOBAL_RELATIVE_ALT_INT: MavFrame.GLOBAL_RELATIVE_ALT,
    MavFrame.GLOBAL_TERRAIN_ALT: MavFrame.GLOBAL_TERRAIN_ALT,
    MavFrame.GLOBAL_TERRAIN_ALT_INT: MavFrame.GLOBAL_TERRAIN_ALT,
}
_INT_FRAME: Mapping[int, int] = {
    MavFrame.GLOBAL: MavFrame.GLOBAL_INT,
    MavFrame.GLOBAL_RELATIVE_ALT: MavFrame.GLOBAL_RELATIVE_ALT_INT,
    MavFrame.GLOBAL_TERRAIN_ALT: MavFrame.GLOBAL_TERRAIN_ALT_INT,
}


def _f32(value: float) -> float:
    return float(np.float32(value))


def exact(value: float) -> float:
    """Kept as the float32 it arrived as (NaN stays NaN)."""
    return _f32(value)


def _truncated(value: float, low: float, high: float) -> float:
    if math.isnan(value):
        return 0.0
    return float(math.trunc(min(max(value, low), high)))


def uint16(value: float) -> float:
    """ArduPilot's float -> uint16_t field: truncated toward zero, 0 for NaN or below zero."""
    return _truncated(value, 0.0, 65535.0)


def int16(value: float) -> float:
    return _truncated(value, -32768.0, 32767.0)


def uint8(value: float) -> float:
    return _truncated(value, 0.0, 255.0)


def positive_flag(value: float) -> float:
    return 1.0 if value > 0 else 0.0


def yaw_deg(value: float) -> float:
    """PX4 keeps yaw as radians wrapped to [0, 2 pi): degrees to 0.01, wrapped (NaN stays NaN)."""
    if not math.isfinite(value):
        return math.nan
    return round(value % 360.0, 2) % 360.0


def _px4_yaw_readback(value: float) -> float:
    if not math.isfinite(value):
        return math.nan
    radians = np.float32(math.radians(value)) % np.float32(2 * math.pi)
    return _f32(math.degrees(float(radians)))


# param index (1..4) -> quantiser, per command. A command not listed keeps all four exactly.
ParamTable = Mapping[int, Mapping[int, Quantiser]]
_ALL_EXACT: Mapping[int, Quantiser] = {1: exact, 2: exact, 3: exact, 4: exact}

PX4_PARAMS: ParamTable = {
    MavCmd.NAV_WAYPOINT: {1: exact, 2: exact, 4: yaw_deg},
    MavCmd.NAV_LOITER_UNLIM: {3: exact, 4: yaw_deg},
    MavCmd.NAV_LOITER_TIME: {1: exact, 2: positive_flag, 3: exact, 4: positive_flag},
    MavCmd.NAV_LAND: {2: exact, 4: yaw_deg},
    MavCmd.NAV_TAKEOFF: {4: yaw_deg},
    MavCmd.DO_JUMP: {1: exact, 2: exact},
}
ARDUPILOT_PARAMS: ParamTable = {  # ArduCopter
    MavCmd.NAV_WAYPOINT: {1: uint16},
    MavCmd.NAV_LOITER_TIME: {1: uint16},
    MavCmd.NAV_LAND: {1: uint16},
    MavCmd.NAV_TAKEOFF: {1: uint16},
    MavCmd.NAV_RETURN_TO_LAUNCH: {},
    MavCmd.DO_JUMP: {1: int16, 2: int16},
    MavCmd.DO_CHANGE_SPEED: {1: uint8, 2: exact, 3: int16},
}
# AP_Mission::stored_in_location, for the commands this project can write.
ARDUPILOT_LOCATION_COMMANDS = frozenset({
    MavCmd.NAV_WAYPOINT, MavCmd.NAV_LOITER_UNLIM, MavCmd.NAV_LOITER_TURNS,
    MavCmd.NAV_LOITER_TIME, MavCmd.NAV_LAND, MavCmd.NAV_TAKEOFF, MavCmd.DO_SET_HOME,
    MavCmd.FENCE_POLYGON_VERTEX_INCLUSION, MavCmd.FENCE_POLYGON_VERTEX_EXCLUSION,
    MavCmd.FENCE_CIRCLE_INCLUSION, MavCmd.FENCE_CIRCLE_EXCLUSION, MavCmd.RALLY_POINT,
})


def _is_ardupilot(flavour: str) -> bool:
    return str(flavour) == "ardupilot"


def _params_of(row: ItemRow) -> tuple[float, float, float, float]:
    return (row.param1, row.param2, row.param3, row.param4)


def _has_position(row: ItemRow, flavour: str) -> bool:
    if _is_ardupilot(flavour):
        return row.command in ARDUPILOT_LOCATION_COMMANDS
    return row.frame in GLOBAL_FRAMES or row.frame == MavFrame.MISSION


def altitude_cm(z_m: float) -> int | None:
    """Altitude to the centimetre (None for NaN or infinity)."""
    return round(z_m * 100.0) if math.isfinite(z_m) else None


def ardupilot_altitude(z_m: float) -> float:
    """The float32 altitude that ArduPilot's truncation to whole cm stores as ``z_m``'s cm."""
    cm = altitude_cm(z_m)
    if cm is None:
        return _f32(z_m)
    return _f32((cm + math.copysign(0.25, cm) if cm else 0.25) / 100.0)


def _param_key(value: float) -> float | str:
    return "nan" if math.isnan(value) else value + 0.0  # -0.0 and 0.0 are one value


CanonicalRow = tuple[object, ...]


def canonical_row(row: ItemRow, flavour: str) -> CanonicalRow:
    """What ``flavour`` keeps of ``row``: equal for a row and its readback, unequal for a change
    the flavour keeps."""
    table = ARDUPILOT_PARAMS if _is_ardupilot(flavour) else PX4_PARAMS
    kept = table.get(row.command, _ALL_EXACT)
    params = tuple((i, _param_key(q(_params_of(row)[i - 1]))) for i, q in sorted(kept.items()))
    key: list[object] = [int(row.command), int(row.mission_type), params]
    if not _is_ardupilot(flavour):
        key.append(int(row.autocontinue))
    if _has_position(row, flavour):
        if row.frame == MavFrame.MISSION and not _is_ardupilot(flavour):
            key += [int(MavFrame.MISSION), int(row.x), int(row.y), _param_key(exact(row.z))]
        else:
            frame_class = int(_FRAME_CLASS.get(row.frame, row.frame))
            key += [frame_class, int(row.x), int(row.y), altitude_cm(row.z)]
    return tuple(key)


def canonical_rows(rows: Sequence[ItemRow], flavour: str) -> tuple[CanonicalRow, ...]:
    """Every row in seq order; ArduPilot's row 0 (home, rewritten by the vehicle) counts only as
    being there."""
    ordered = sorted(rows, key=lambda r: r.seq)
    out = [canonical_row(r, flavour) for r in ordered]
    if _is_ardupilot(flavour) and out and ordered[0].seq == 0 and ordered[0].mission_type == 0:
        out[0] = ("home",)
    return tuple(out)


def stored_row(row: ItemRow, flavour: str) -> ItemRow:
    """The row an autopilot of ``flavour`` answers on readback after storing ``row``."""
    if _is_ardupilot(flavour):
        return _ardupilot_stored(row)
    return _px4_stored(row)


def _kept_params(row: ItemRow, table: ParamTable,
                 readback: Callable[[int, Quantiser, float], float]) -> dict[str, float]:
    kept = table.get(row.command, _ALL_EXACT)
    values = _params_of(row)
    return {f"param{i}": readback(i, kept[i], values[i - 1]) if i in kept else 0.0
            for i in range(1, 5)}


def _px4_stored(row: ItemRow) -> ItemRow:
    def back(_i: int, q: Quantiser, value: float) -> float:
        return _px4_yaw_readback(value) if q is yaw_deg else (
            positive_flag(value) if q is positive_flag else exact(value))

    if row.frame == MavFrame.MISSION:
        return replace(row, current=0)
    params = _kept_params(row, PX4_PARAMS, back)
    return replace(row, frame=_INT_FRAME.get(row.frame, row.frame), current=0, **params)


def _ardupilot_stored(row: ItemRow) -> ItemRow:
    params = _kept_params(row, ARDUPILOT_PARAMS, lambda _i, q, v: q(v))
    if row.command not in ARDUPILOT_LOCATION_COMMANDS:
        return replace(row, frame=MavFrame.MISSION, x=0, y=0, z=0.0, autocontinue=1, current=0,
                       **params)
    z = row.z
    if math.isfinite(z):
        stored_cm = math.trunc(float(np.float32(z) * np.float32(100.0)))
        z = float(np.float32(stored_cm) * np.float32(0.01))
    frame = {MavFrame.GLOBAL_INT: MavFrame.GLOBAL, MavFrame.MISSION: MavFrame.GLOBAL,
             MavFrame.GLOBAL_RELATIVE_ALT_INT: MavFrame.GLOBAL_RELATIVE_ALT,
             MavFrame.GLOBAL_TERRAIN_ALT_INT: MavFrame.GLOBAL_TERRAIN_ALT}.get(row.frame, row.frame)
    return replace(row, frame=frame, z=z, autocontinue=1, current=0, **params)
