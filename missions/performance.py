"""The one multirotor performance model: power against airspeed, wind, climb, dwell.

Power in level flight follows the rotary-wing model of Zeng, Xu & Zhang (2019, "Energy
minimization for wireless communication with rotary-wing UAV"):

    P(V) = P0 (1 + 3 V^2 / U_tip^2) + Pi (sqrt(1 + V^4 / (4 v0^4)) - V^2 / (2 v0^2))^(1/2)
           + k_par V^3

with V the airspeed: blade profile, induced and parasite power. It is U-shaped: hovering costs
more than cruising near the minimum-power speed, and fast flight costs more again.

Wind acts through airspeed: a multirotor holds its commanded *ground* speed along the track, so its
air velocity is v_ground * track - wind. Hovering in wind is flying at airspeed |wind|. Climbing
adds m g v_z / eta; descending is charged as level flight (no credit: conservative).

The planner, the onboard estimator and the simulator all use this module: the planner and the
agent with ``PLANNER_ESTIMATE``, the simulator with ``TRUTH`` (slightly hungrier, because real
estimates are optimistic, as the paper's safe-return trials showed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

GRAVITY_M_S2 = 9.80665
AIR_DENSITY_KG_M3 = 1.225


@dataclass(frozen=True, slots=True, kw_only=True)
class PerformanceParams:
    """Parameters of the power model and the flight envelope."""

    name: str
    mass_kg: float = 2.6
    blade_profile_power_w: float = 91.0
    induced_power_w: float = 124.0
    tip_speed_m_s: float = 120.0
    hover_induced_velocity_m_s: float = 3.0
    parasite_coefficient_w_s3_m3: float = 0.13
    climb_efficiency: float = 0.7
    avionics_power_w: float = 8.0
    cruise_speed_m_s: float = 6.0
    max_speed_m_s: float = 12.0
    climb_speed_m_s: float = 2.0
    descent_speed_m_s: float = 1.5
    drag_area_m2: float = 0.3

    def __post_init__(self) -> None:
        for name in (
            "mass_kg", "tip_speed_m_s", "hover_induced_velocity_m_s", "climb_efficiency",
            "cruise_speed_m_s", "max_speed_m_s", "climb_speed_m_s", "descent_speed_m_s",
            "drag_area_m2",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        for name in ("blade_profile_power_w", "induced_power_w", "parasite_coefficient_w_s3_m3",
                     "avionics_power_w"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a non-negative number, got {value!r}")
        if self.cruise_speed_m_s > self.max_speed_m_s:
            raise ValueError(
                f"cruise_speed_m_s {self.cruise_speed_m_s} exceeds max_speed_m_s {self.max_speed_m_s}"
            )


PLANNER_ESTIMATE = PerformanceParams(name="planner_estimate")
TRUTH = replace(
    PLANNER_ESTIMATE, name="truth", blade_profile_power_w=94.0, induced_power_w=128.0,
    parasite_coefficient_w_s3_m3=0.135,
)


@dataclass(frozen=True, slots=True, kw_only=True)
class FlightCondition:
    """What degrades flight: wind (ENU, m/s), a speed factor (speed-loss fault), extra power."""

    wind_east_m_s: float = 0.0
    wind_north_m_s: float = 0.0
    speed_factor: float = 1.0
    extra_power_w: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed_factor) and 0.05 <= self.speed_factor <= 1.0):
            raise ValueError(f"speed_factor must be in [0.05, 1], got {self.speed_factor!r}")
        if not (math.isfinite(self.extra_power_w) and self.extra_power_w >= 0):
            raise ValueError(f"extra_power_w must be >= 0, got {self.extra_power_w!r}")
        if not (math.isfinite(self.wind_east_m_s) and math.isfinite(self.wind_north_m_s)):
            raise ValueError("wind components must be finite")

    @property
    def wind_speed_m_s(self) -> float:
        return math.hypot(self.wind_east_m_s, self.wind_north_m_s)


def wind_speed_from_force(force_n: float, params: PerformanceParams) -> float:
    """The wind speed that pushes on the airframe with ``force_n`` (the paper draws 1.5-3.5 N).

    F = rho/2 * CdA * v^2, so v = sqrt(2 F / (rho CdA)); with CdA 0.3 m^2, 1.5-3.5 N is 2.9-4.4 m/s.
    """
    if not (math.isfinite(force_n) and force_n >= 0):
        raise ValueError(f"wind force must be >= 0 N, got {force_n!r}")
    return math.sqrt(2.0 * force_n / (AIR_DENSITY_KG_M3 * params.drag_area_m2))


def level_power_w(airspeed_m_s: ArrayLike, params: PerformanceParams) -> NDArray[np.float64]:
    """Electrical power in level flight at an airspeed (vectorised), avionics included."""
    v = np.asarray(airspeed_m_s, dtype=np.float64)
    v0 = params.hover_induced_velocity_m_s
    profile = params.blade_profile_power_w * (1.0 + 3.0 * v**2 / params.tip_speed_m_s**2)
    induced = params.induced_power_w * np.sqrt(
        np.sqrt(1.0 + v**4 / (4.0 * v0**4)) - v**2 / (2.0 * v0**2)
    )
    parasite = params.parasite_coefficient_w_s3_m3 * v**3
    return profile + induced + parasite + params.avionics_power_w


def climb_power_w(climb_rate_m_s: ArrayLike, params: PerformanceParams) -> NDArray[np.float64]:
    """What climbing adds to level flight, m g v_z / eta (vectorised); a descent is charged as
    level flight."""
    rate = np.maximum(np.asarray(climb_rate_m_s, dtype=np.float64), 0.0)
    return params.mass_kg * GRAVITY_M_S2 * rate / params.climb_efficiency


def power_at_airspeed_w(airspeed_m_s: float, climb_rate_m_s: float,
                        params: PerformanceParams) -> float:
    """Electrical power flying at an airspeed while climbing (or descending) at a rate."""
    level = float(level_power_w(airspeed_m_s, params))
    return level + float(climb_power_w(climb_rate_m_s, params))


def hover_power_w(params: PerformanceParams, condition: FlightCondition) -> float:
    """Holding position in wind is flying at airspeed |wind|."""
    return float(level_power_w(condition.wind_speed_m_s, params)) + condition.extra_power_w


def ground_speed_m_s(params: PerformanceParams, condition: FlightCondition) -> float:
    return params.cruise_speed_m_s * condition.speed_factor


def segment_resources(
    start_enu_m: NDArray[np.float64], end_enu_m: NDArray[np.float64],
    params: PerformanceParams, condition: FlightCondition,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(distance m, time s, energy Wh) of straight segments (..., 3) -> (...,) each.

    Horizontal motion at the commanded ground speed and vertical motion at the climb or descent
    rate happen together; a segment lasts as long as the slower of the two.
    """
    delta = np.asarray(end_enu_m, dtype=np.float64) - np.asarray(start_enu_m, dtype=np.float64)
    horizontal = np.hypot(delta[..., 0], delta[..., 1])
    vertical = delta[..., 2]
    vg = ground_speed_m_s(params, condition)
    vz_max = np.where(vertical > 0, params.climb_speed_m_s, params.descent_speed_m_s)
    time_s = np.maximum(horizontal / vg, np.abs(vertical) / vz_max)
    safe_t = np.where(time_s > 0, time_s, 1.0)
    track = np.where(horizontal[..., None] > 0, delta[..., :2] / np.where(
        horizontal[..., None] > 0, horizontal[..., None], 1.0), 0.0)
    ground_velocity = track * (horizontal / safe_t)[..., None]
    wind = np.array([condition.wind_east_m_s, condition.wind_north_m_s])
    airspeed = np.linalg.norm(ground_velocity - wind, axis=-1)
    power = (level_power_w(airspeed, params) + climb_power_w(vertical / safe_t, params)
             + condition.extra_power_w)
    energy_wh = power * time_s / 3600.0
    distance_m = np.hypot(horizontal, vertical)
    return distance_m, time_s, energy_wh


def dwell_resources(
    dwell_s: float, params: PerformanceParams, condition: FlightCondition
) -> tuple[float, float, float]:
    """(0 m, dwell s, Wh) of holding position for ``dwell_s``."""
    return 0.0, float(dwell_s), hover_power_w(params, condition) * dwell_s / 3600.0


def polyline_resources(
    points_enu_m: NDArray[np.float64], params: PerformanceParams, condition: FlightCondition
) -> tuple[float, float, float]:
    """Sum of (distance m, time s, energy Wh) along a polyline (k, 3)."""
    pts = np.asarray(points_enu_m, dtype=np.float64)
    if len(pts) < 2:
        return 0.0, 0.0, 0.0
    d, t, e = segment_resources(pts[:-1], pts[1:], params, condition)
    return float(d.sum()), float(t.sum()), float(e.sum())
