"""Wind from ground velocity and airspeed magnitude."""

from __future__ import annotations

import math

import numpy as np

from onboard.estimators.wind import WindEstimator
from onboard.telemetry import TelemetrySample


def test_wind_recovered_from_varied_tracks() -> None:
    """Flying several headings in a 4 m/s wind recovers it within 0.3 m/s per component."""
    rng = np.random.default_rng(0)
    wind = np.array([3.0, -2.6])
    est = WindEstimator()
    for k in range(200):
        heading = 2 * math.pi * (k // 20) / 10
        vg = 6.0 * np.array([math.cos(heading), math.sin(heading)])
        air = float(np.linalg.norm(vg - wind)) + rng.normal(0, 0.2)
        w = est.update(TelemetrySample(
            time_s=float(k), voltage_v=15.0, cell_voltages_v=(3.8,) * 4, current_a=10.0,
            position_enu_m=(0.0, 0.0, 30.0), velocity_enu_m_s=(*(vg + rng.normal(0, 0.1, 2)), 0.0),
            airspeed_m_s=air), float(k))
    assert abs(w.east_m_s - wind[0]) < 0.3 and abs(w.north_m_s - wind[1]) < 0.3
