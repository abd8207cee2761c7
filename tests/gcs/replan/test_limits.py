"""A request's limits: its low end, minus the hover, shrunk by the margin."""

from __future__ import annotations

import math

from gcs.replan.limits import limits_for
from missions.mavlink.replan import ReplanFault, ReplanRequest
from missions.performance import PLANNER_ESTIMATE, FlightCondition, hover_power_w


def _request(*, distance_std_m: float = 0.0, time_std_s: float = 0.0,
             energy_std_wh: float = 0.0) -> ReplanRequest:
    return ReplanRequest(
        request_id=1, time_boot_ms=0, lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=518.0,
        next_seq=3,
        remaining_distance_m=2000.0, remaining_distance_std_m=distance_std_m,
        remaining_flight_time_s=800.0, remaining_flight_time_std_s=time_std_s,
        remaining_energy_wh=40.0, remaining_energy_std_wh=energy_std_wh,
        fault_type=ReplanFault.CELL_LOSS, fault_magnitude=1.0, wind_north_m_s=0.0,
        wind_east_m_s=0.0, speed_factor=1.0, parasitic_power_w=0.0)


def test_limits_subtract_the_hover_then_apply_the_margin() -> None:
    """3.5 s of hover (2 s round trip + 1.5 s planning) comes off before the 10 % margin."""
    cond = FlightCondition()
    got = limits_for(_request(), params=PLANNER_ESTIMATE, condition=cond, hover_s=3.5,
                     margin=0.1)
    assert math.isclose(got.time_s, (800.0 - 3.5) * 0.9)
    hover_wh = hover_power_w(PLANNER_ESTIMATE, cond) * 3.5 / 3600.0
    assert math.isclose(got.energy_wh, (40.0 - hover_wh) * 0.9)
    assert math.isclose(got.distance_m, 1800.0)


def test_limits_take_the_low_end_of_the_estimate() -> None:
    """Energy and distance minus one sigma, flight time at the 5th percentile (1.645 sigma),
    before the hover and the margin."""
    cond = FlightCondition()
    got = limits_for(_request(distance_std_m=100.0, time_std_s=20.0, energy_std_wh=2.0),
                     params=PLANNER_ESTIMATE, condition=cond, hover_s=3.5, margin=0.1)
    hover_wh = hover_power_w(PLANNER_ESTIMATE, cond) * 3.5 / 3600.0
    assert math.isclose(got.time_s, (800.0 - 1.645 * 20.0 - 3.5) * 0.9)
    assert math.isclose(got.energy_wh, (40.0 - 2.0 - hover_wh) * 0.9)
    assert math.isclose(got.distance_m, 1900.0 * 0.9)
