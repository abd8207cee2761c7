"""The mission model: what a vehicle flies, independent of any file format or wire encoding."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from missions.commands import GLOBAL_FRAMES, MavCmd, MavFrame, MissionType


@dataclass(frozen=True, slots=True, kw_only=True)
class GeoPoint:
    """A WGS84 position; altitude above mean sea level in metres."""

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lat_deg) and -90.0 <= self.lat_deg <= 90.0):
            raise ValueError(f"lat_deg out of range: {self.lat_deg!r}")
        if not (math.isfinite(self.lon_deg) and -180.0 <= self.lon_deg <= 180.0):
            raise ValueError(f"lon_deg out of range: {self.lon_deg!r}")
        if not math.isfinite(self.alt_amsl_m):
            raise ValueError(f"alt_amsl_m not finite: {self.alt_amsl_m!r}")


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionItem:
    """One mission item as MAVLink defines it, with x/y/z in the units of its frame.

    For global frames x is latitude and y longitude in degrees and z altitude in metres (relative,
    AMSL or terrain, by frame); for local frames x/y/z are metres; for MAV_FRAME_MISSION they are
    the command's raw params 5-7. Params keep NaN: for a waypoint, yaw (param4) NaN means "keep
    heading", which is not the same as 0 (north).
    """

    command: int
    frame: int = MavFrame.GLOBAL_RELATIVE_ALT
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    autocontinue: bool = True

    @property
    def is_global(self) -> bool:
        return self.frame in GLOBAL_FRAMES

    @property
    def is_nav(self) -> bool:
        """True for NAV_* commands that have a position (ids below 95 in common.xml)."""
        return self.command < 95 and self.command not in (MavCmd.NAV_RETURN_TO_LAUNCH, MavCmd.NAV_DELAY)

    def params(self) -> tuple[float, float, float, float, float, float, float]:
        return (self.param1, self.param2, self.param3, self.param4, self.x, self.y, self.z)


def waypoint(
    *, lat_deg: float, lon_deg: float, alt_rel_m: float, hold_s: float = 0.0,
    acceptance_m: float = 0.0, yaw_deg: float = math.nan,
) -> MissionItem:
    """A NAV_WAYPOINT at a relative altitude; ``hold_s`` is the dwell (param1)."""
    return MissionItem(
        command=MavCmd.NAV_WAYPOINT, frame=MavFrame.GLOBAL_RELATIVE_ALT,
        param1=hold_s, param2=acceptance_m, param3=0.0, param4=yaw_deg,
        x=lat_deg, y=lon_deg, z=alt_rel_m,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class Mission:
    """An ordered list of items of one mission type, with the planned home if known."""

    items: tuple[MissionItem, ...] = ()
    home: GeoPoint | None = None
    mission_type: MissionType = MissionType.MISSION
    extra: dict[str, object] = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "items", tuple(self.items))
        if self.mission_type == MissionType.ALL:
            raise ValueError("a Mission holds one mission type, not ALL")

    def __len__(self) -> int:
        return len(self.items)
