"""Local ENU metres <-> WGS84, through ECEF (exact, no flat-earth approximation).

The environment is laid out in a local East-North-Up frame whose origin is a geodetic point; every
ENU position therefore also has a latitude, longitude and AMSL altitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)


@dataclass(frozen=True, slots=True, kw_only=True)
class GeodeticOrigin:
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lat_deg) and -90.0 < self.lat_deg < 90.0):
            raise ValueError(f"origin lat_deg out of range: {self.lat_deg!r}")
        if not (math.isfinite(self.lon_deg) and -180.0 <= self.lon_deg <= 180.0):
            raise ValueError(f"origin lon_deg out of range: {self.lon_deg!r}")
        if not math.isfinite(self.alt_amsl_m):
            raise ValueError(f"origin alt_amsl_m not finite: {self.alt_amsl_m!r}")


def _geodetic_to_ecef(lat: NDArray, lon: NDArray, alt: NDArray) -> NDArray:
    lat_r, lon_r = np.radians(lat), np.radians(lon)
    n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * np.sin(lat_r) ** 2)
    x = (n + alt) * np.cos(lat_r) * np.cos(lon_r)
    y = (n + alt) * np.cos(lat_r) * np.sin(lon_r)
    z = (n * (1.0 - WGS84_E2) + alt) * np.sin(lat_r)
    return np.stack([x, y, z], axis=-1)


def _ecef_to_geodetic(xyz: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    lon = np.arctan2(y, x)
    p = np.hypot(x, y)
    lat = np.arctan2(z, p * (1.0 - WGS84_E2))
    # Fixed-point iteration converges to well below a micrometre in a few steps at any altitude
    # an aircraft flies.
    for _ in range(6):
        n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)
        alt = p / np.cos(lat) - n
        lat = np.arctan2(z, p * (1.0 - WGS84_E2 * n / (n + alt)))
    n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * np.sin(lat) ** 2)
    alt = p / np.cos(lat) - n
    return np.degrees(lat), np.degrees(lon), alt


def _rotation(origin: GeodeticOrigin) -> NDArray:
    lat, lon = math.radians(origin.lat_deg), math.radians(origin.lon_deg)
    sl, cl, so, co = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
    return np.array([[-so, co, 0.0], [-sl * co, -sl * so, cl], [cl * co, cl * so, sl]])


def enu_to_geodetic(origin: GeodeticOrigin, enu_m: ArrayLike) -> NDArray[np.float64]:
    """ENU metres (..., 3) -> (..., 3) of (lat_deg, lon_deg, alt_amsl_m)."""
    enu = np.asarray(enu_m, dtype=np.float64)
    o = np.array([origin.lat_deg]), np.array([origin.lon_deg]), np.array([origin.alt_amsl_m])
    ecef0 = _geodetic_to_ecef(*o)[0]
    ecef = ecef0 + enu @ _rotation(origin)
    lat, lon, alt = _ecef_to_geodetic(ecef)
    return np.stack([lat, lon, alt], axis=-1)


def geodetic_to_enu(origin: GeodeticOrigin, lla: ArrayLike) -> NDArray[np.float64]:
    """(..., 3) of (lat_deg, lon_deg, alt_amsl_m) -> ENU metres (..., 3)."""
    lla = np.asarray(lla, dtype=np.float64)
    o = np.array([origin.lat_deg]), np.array([origin.lon_deg]), np.array([origin.alt_amsl_m])
    ecef0 = _geodetic_to_ecef(*o)[0]
    ecef = _geodetic_to_ecef(lla[..., 0], lla[..., 1], lla[..., 2])
    return (ecef - ecef0) @ _rotation(origin).T
