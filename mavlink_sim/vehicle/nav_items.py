"""What the vehicle makes of stored mission rows: one navigation step per seq.

Rows are kept verbatim by the mission server; here they become targets in local ENU metres.
Global frames carry degE7 (frames 0/5 AMSL altitude, 3/6 and 10/11 relative to home); a
takeoff or land at lat/lon 0 means "where the vehicle is"; a NaN altitude keeps the current one.
Items the simulator does not fly (camera, gimbal, unknown commands, local frames, positions off
the globe) are skipped, as an autopilot steps over items it cannot execute.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from missions.commands import GLOBAL_FRAMES, MavCmd, MavFrame
from missions.environment import Environment
from missions.geo import geodetic_to_enu
from missions.items import ItemRow


class Step(StrEnum):
    TAKEOFF = "takeoff"
    WAYPOINT = "waypoint"  # fly there, then hold hold_s
    LOITER = "loiter"  # fly there and hold for ever
    LAND = "land"
    RTL = "rtl"
    SPEED = "speed"
    DELAY = "delay"
    SKIP = "skip"


@dataclass(frozen=True, slots=True, kw_only=True)
class NavItem:
    seq: int
    command: int
    step: Step
    east_m: float = math.nan  # NaN: where the vehicle is
    north_m: float = math.nan
    up_m: float = math.nan  # ENU up (home's altitude plus the relative altitude); NaN: keep
    hold_s: float = 0.0
    speed_m_s: float = math.nan

    @property
    def has_position(self) -> bool:
        return math.isfinite(self.east_m) and math.isfinite(self.north_m)


_AMSL_FRAMES = frozenset({MavFrame.GLOBAL, MavFrame.GLOBAL_INT})
_POSITIONED = {
    MavCmd.NAV_WAYPOINT: Step.WAYPOINT, MavCmd.NAV_LOITER_TIME: Step.WAYPOINT,
    MavCmd.NAV_LOITER_UNLIM: Step.LOITER, MavCmd.NAV_LOITER_TURNS: Step.WAYPOINT,
    MavCmd.NAV_LAND: Step.LAND, MavCmd.NAV_TAKEOFF: Step.TAKEOFF,
}


def _finite_or(value: float, default: float) -> float:
    return value if math.isfinite(value) else default


def to_nav_item(row: ItemRow, env: Environment) -> NavItem:
    cmd = row.command
    if cmd == MavCmd.NAV_RETURN_TO_LAUNCH:
        return NavItem(seq=row.seq, command=cmd, step=Step.RTL)
    if cmd == MavCmd.DO_CHANGE_SPEED:
        speed = row.param2
        ok = math.isfinite(speed) and speed > 0
        return NavItem(seq=row.seq, command=cmd, step=Step.SPEED if ok else Step.SKIP,
                       speed_m_s=speed if ok else math.nan)
    if cmd == MavCmd.NAV_DELAY:
        return NavItem(seq=row.seq, command=cmd, step=Step.DELAY,
                       hold_s=max(_finite_or(row.param1, 0.0), 0.0))
    step = _POSITIONED.get(cmd)  # type: ignore[call-overload]
    if step is None or row.frame not in GLOBAL_FRAMES:
        return NavItem(seq=row.seq, command=cmd, step=Step.SKIP)
    home_up = env.base.alt_m
    if row.frame in _AMSL_FRAMES:
        up = row.z - env.origin.alt_amsl_m if math.isfinite(row.z) else math.nan
    else:
        up = home_up + row.z if math.isfinite(row.z) else math.nan
    hold = max(_finite_or(row.param1, 0.0), 0.0) if step is Step.WAYPOINT else 0.0
    if row.x == 0 and row.y == 0 and step in (Step.TAKEOFF, Step.LAND):
        return NavItem(seq=row.seq, command=cmd, step=step, up_m=up, hold_s=hold)
    lat, lon = row.x / 1e7, row.y / 1e7
    if not (-90.0 < lat < 90.0 and -180.0 <= lon <= 180.0):
        return NavItem(seq=row.seq, command=cmd, step=Step.SKIP)
    if step is Step.TAKEOFF:
        # PX4 and ArduPilot climb where they stand; the item's lat/lon are informative.
        return NavItem(seq=row.seq, command=cmd, step=step, up_m=up)
    enu = geodetic_to_enu(env.origin, np.array([lat, lon, env.origin.alt_amsl_m]))
    return NavItem(seq=row.seq, command=cmd, step=step, east_m=float(enu[0]),
                   north_m=float(enu[1]), up_m=up, hold_s=hold)


def to_nav_items(rows: tuple[ItemRow, ...], env: Environment, *, home_at_seq0: bool
                 ) -> tuple[NavItem, ...]:
    """One NavItem per row, in seq order; ArduPilot's home row (seq 0) is never flown."""
    items = [to_nav_item(r, env) for r in sorted(rows, key=lambda r: r.seq)]
    if home_at_seq0 and items:
        items[0] = NavItem(seq=items[0].seq, command=items[0].command, step=Step.SKIP)
    return tuple(items)
