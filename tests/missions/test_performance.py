"""The shared multirotor performance model."""

from __future__ import annotations

import numpy as np
import pytest

from missions.performance import (
    PLANNER_ESTIMATE, TRUTH, FlightCondition, PerformanceParams, hover_power_w, level_power_w,
    segment_resources, wind_speed_from_force,
)


def test_power_is_u_shaped() -> None:
    """Hover costs more than cruising near the minimum-power speed, and fast flight costs more."""
    p = level_power_w(np.array([0.0, 6.0, 14.0]), PLANNER_ESTIMATE)
    assert p[1] < p[0] and p[1] < p[2]


@pytest.mark.parametrize("force_n", [1.5, 2.5, 3.5])
def test_upwind_leg_costs_more_energy_than_downwind(force_n: float) -> None:
    """Over the paper's wind range, flying into the wind costs more than flying with it."""
    speed = wind_speed_from_force(force_n, PLANNER_ESTIMATE)
    cond = FlightCondition(wind_east_m_s=speed)
    a, b = np.array([0.0, 0.0, 30.0]), np.array([200.0, 0.0, 30.0])
    _, _, downwind = segment_resources(a, b, PLANNER_ESTIMATE, cond)
    _, _, upwind = segment_resources(b, a, PLANNER_ESTIMATE, cond)
    assert upwind > downwind * 1.02


def test_climb_costs_more_than_level() -> None:
    """Climbing 30 m over a 100 m leg costs more energy than the level leg."""
    cond = FlightCondition()
    _, _, level = segment_resources(np.array([0, 0, 30.0]), np.array([100, 0, 30.0]),
                                    PLANNER_ESTIMATE, cond)
    _, _, climb = segment_resources(np.array([0, 0, 0.0]), np.array([100, 0, 30.0]),
                                    PLANNER_ESTIMATE, cond)
    assert climb > level


def test_speed_loss_lengthens_legs() -> None:
    """A 30% speed loss makes a leg take 1/0.7 times as long."""
    a, b = np.array([0, 0, 30.0]), np.array([120, 0, 30.0])
    _, t_ok, _ = segment_resources(a, b, PLANNER_ESTIMATE, FlightCondition())
    _, t_slow, _ = segment_resources(a, b, PLANNER_ESTIMATE, FlightCondition(speed_factor=0.7))
    assert t_slow == pytest.approx(t_ok / 0.7)


def test_hover_in_wind_is_flight_at_wind_airspeed() -> None:
    """Holding position in a 4 m/s wind draws the level power at 4 m/s airspeed, plus extra."""
    cond = FlightCondition(wind_north_m_s=4.0, extra_power_w=30.0)
    assert hover_power_w(PLANNER_ESTIMATE, cond) == pytest.approx(
        float(level_power_w(4.0, PLANNER_ESTIMATE)) + 30.0)


def test_truth_is_hungrier_than_the_estimate() -> None:
    """The simulator's truth draws more power than the planner assumes (optimistic estimates)."""
    assert level_power_w(5.0, TRUTH) > level_power_w(5.0, PLANNER_ESTIMATE)


def test_wind_force_range_maps_to_plausible_speeds() -> None:
    """1.5-3.5 N of wind force is roughly 3-4.5 m/s of wind."""
    lo = wind_speed_from_force(1.5, PLANNER_ESTIMATE)
    hi = wind_speed_from_force(3.5, PLANNER_ESTIMATE)
    assert 2.5 < lo < hi < 5.0


def test_params_reject_non_positive_speed() -> None:
    """A zero cruise speed is refused, naming the field."""
    with pytest.raises(ValueError, match="cruise_speed_m_s"):
        PerformanceParams(name="bad", cruise_speed_m_s=0.0)
