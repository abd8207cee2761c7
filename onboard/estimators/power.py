"""The power the performance model asks for in one sample's flight condition (pure).

The fault detector compares it with the measured draw; when the autopilot measures no current
(a vehicle without a current sensor, or PX4's simulated battery) the health monitor takes the
current from it instead (``modelled_current_a``).
"""

from __future__ import annotations

import math

from missions.performance import PerformanceParams, power_at_airspeed_w
from onboard.telemetry import TelemetrySample


def model_power_w(sample: TelemetrySample, params: PerformanceParams,
                  wind_en_m_s: tuple[float, float]) -> float:
    """Level flight at the sample's airspeed (its ground speed less the wind when the vehicle
    reports none) plus the climb's share of its weight; descents cost nothing extra."""
    air = sample.airspeed_m_s
    if not math.isfinite(air):
        ve, vn, _ = sample.velocity_enu_m_s
        air = math.hypot(ve - wind_en_m_s[0], vn - wind_en_m_s[1])
    return power_at_airspeed_w(air, sample.velocity_enu_m_s[2], params)


def modelled_current_a(sample: TelemetrySample, params: PerformanceParams,
                       wind_en_m_s: tuple[float, float]) -> float:
    """The pack current that delivers the modelled power at the measured pack voltage."""
    if not sample.voltage_v > 0:
        raise ValueError(f"a modelled current needs a pack voltage, got {sample.voltage_v!r}")
    return model_power_w(sample, params, wind_en_m_s) / sample.voltage_v
