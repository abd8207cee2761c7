"""What the agent knows at one instant, as the link layer assembles it from MAVLink.

Positions and velocities are local ENU (east, north, up) in metres about the mission's origin;
``time_s`` is the vehicle clock (SYSTEM_TIME / time_boot_ms), never wall time. Battery values
are the raw measurements (per-group cell voltages, the sensed current and its coulomb count):
the autopilot's own remaining-charge guesses are deliberately absent. An autopilot that measures
no current gives samples with ``current_sensed`` false and a NaN current.
"""

from __future__ import annotations

import math
from collections.abc import AsyncIterator
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from missions.geo import GeodeticOrigin, enu_to_geodetic, geodetic_to_enu


@dataclass(frozen=True, slots=True, kw_only=True)
class TelemetrySample:
    """One instant of vehicle state as the agent sees it."""

    time_s: float
    voltage_v: float
    cell_voltages_v: tuple[float, ...]  # one per series group; a shorted group reads ~0 V
    current_a: float  # measured (a parasitic draw upstream of the sensor is missing here)
    # False when the autopilot measures no current: current_a is NaN off the link, and the
    # health monitor models it (``battery.current_fallback``).
    current_sensed: bool = True
    consumed_ah: float = math.nan  # BATTERY_STATUS current_consumed, from the measured current
    position_enu_m: tuple[float, float, float]
    velocity_enu_m_s: tuple[float, float, float]  # ground velocity
    airspeed_m_s: float = math.nan  # VFR_HUD; NaN when the vehicle has no estimate
    mode: str = ""  # "MISSION", "HOLD", "RTL", "LAND", ...
    mission_seq: int = -1  # MISSION_CURRENT; -1 before a mission is known

    def __post_init__(self) -> None:
        if not math.isfinite(self.time_s):
            raise ValueError(f"time_s must be finite, got {self.time_s!r}")
        if len(self.position_enu_m) != 3 or len(self.velocity_enu_m_s) != 3:
            raise ValueError("position_enu_m and velocity_enu_m_s need three components")
        object.__setattr__(self, "cell_voltages_v", tuple(float(v) for v in self.cell_voltages_v))
        object.__setattr__(self, "position_enu_m", tuple(float(v) for v in self.position_enu_m))
        object.__setattr__(
            self, "velocity_enu_m_s", tuple(float(v) for v in self.velocity_enu_m_s)
        )

    @property
    def ground_speed_m_s(self) -> float:
        return math.hypot(self.velocity_enu_m_s[0], self.velocity_enu_m_s[1])


@dataclass(frozen=True, slots=True, kw_only=True)
class Home:
    """HOME_POSITION: the origin of the positions in samples (up: the height above home)."""

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float

    @property
    def origin(self) -> GeodeticOrigin:
        return GeodeticOrigin(lat_deg=self.lat_deg, lon_deg=self.lon_deg,
                              alt_amsl_m=self.alt_amsl_m)

    def to_enu(self, lat_deg: float, lon_deg: float, up_m: float) -> tuple[float, float, float]:
        # Only the horizontal part comes from the geodesy; up stays the height above home, so
        # it matches relative-altitude items exactly.
        e, n, _ = geodetic_to_enu(self.origin, np.array([lat_deg, lon_deg, self.alt_amsl_m]))
        return float(e), float(n), float(up_m)

    def to_geodetic(self, enu_m: tuple[float, float, float]) -> tuple[float, float, float]:
        lat, lon, _ = enu_to_geodetic(self.origin, np.array([enu_m[0], enu_m[1], 0.0]))
        return float(lat), float(lon), self.alt_amsl_m + float(enu_m[2])


class TelemetrySource(Protocol):
    """The link layer's face towards the agent: samples in vehicle-time order."""

    def samples(self) -> AsyncIterator[TelemetrySample]: ...
