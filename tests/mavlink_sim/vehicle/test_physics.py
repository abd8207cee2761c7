"""Point-mass motion, power and obstacle contact."""

from __future__ import annotations

import math

import pytest

from missions.performance import TRUTH, level_power_w
from mavlink_sim.vehicle.physics import (
    ConvexObstacle,
    Kinematics,
    Limits,
    brake,
    flight_power_w,
    move_toward,
    obstacle_hit,
    turn_speed_m_s,
)

LIMITS = Limits(speed_m_s=6.0, climb_m_s=2.0, descent_m_s=1.5, accel_m_s2=2.5)


def _fly(state: Kinematics, target: tuple[float, float, float], steps: int
         ) -> tuple[Kinematics, bool, float]:
    top = 0.0
    done = False
    for _ in range(steps):
        state, done = move_toward(state, target, LIMITS, exit_speed_m_s=0.0, dt_s=0.1)
        top = max(top, math.hypot(*state.velocity_enu_m_s[:2]))
        if done:
            break
    return state, done, top


def test_move_toward_arrives_exactly_at_the_target() -> None:
    """A 100 m leg ends on the target point, not near it."""
    state, done, _ = _fly(Kinematics(position_enu_m=(0.0, 0.0, 30.0)), (100.0, 0.0, 30.0), 400)
    assert done
    assert state.position_enu_m == pytest.approx((100.0, 0.0, 30.0), abs=1e-9)


def test_move_toward_never_exceeds_the_speed_limit() -> None:
    """Track speed stays at or below the cruise limit."""
    _, _, top = _fly(Kinematics(position_enu_m=(0.0, 0.0, 30.0)), (200.0, 50.0, 30.0), 800)
    assert top == pytest.approx(6.0, abs=1e-9)


def test_move_toward_limits_acceleration() -> None:
    """From rest, speed grows by at most accel * dt per step."""
    state, _ = move_toward(Kinematics(position_enu_m=(0.0, 0.0, 30.0)), (100.0, 0.0, 30.0),
                           LIMITS, exit_speed_m_s=0.0, dt_s=0.1)
    assert math.hypot(*state.velocity_enu_m_s[:2]) == pytest.approx(0.25)


def test_move_toward_climbs_at_the_climb_rate() -> None:
    """A vertical move goes at the climb limit."""
    state, _ = move_toward(Kinematics(position_enu_m=(0.0, 0.0, 0.0)), (0.0, 0.0, 30.0),
                           LIMITS, exit_speed_m_s=0.0, dt_s=1.0)
    assert state.position_enu_m[2] == pytest.approx(2.0)


@pytest.mark.parametrize(("b", "expected"), [((20.0, 0.0, 0.0), 6.0), ((10.0, 10.0, 0.0), 0.0),
                                              ((0.0, 0.0, 0.0), 0.0)])
def test_turn_speed_depends_on_the_turn_angle(b: tuple[float, float, float],
                                              expected: float) -> None:
    """Straight on keeps cruise speed; a right angle or a U-turn stops at the bend."""
    assert turn_speed_m_s(6.0, (0.0, 0.0, 0.0), (10.0, 0.0, 0.0), b) == pytest.approx(expected)


def test_brake_comes_to_rest() -> None:
    """Holding from 6 m/s stops within the stopping distance."""
    state = Kinematics(position_enu_m=(0.0, 0.0, 30.0), velocity_enu_m_s=(6.0, 0.0, 0.0))
    for _ in range(50):
        state = brake(state, LIMITS, dt_s=0.1)
    assert state.velocity_enu_m_s[:2] == (0.0, 0.0)
    assert state.position_enu_m[0] == pytest.approx(36.0 / 5.0, abs=0.2)


def test_power_is_the_shared_model_at_the_airspeed() -> None:
    """Level power at |ground velocity - wind|: a 3 m/s headwind at 6 m/s is 9 m/s airspeed."""
    p = flight_power_w((6.0, 0.0, 0.0), (-3.0, 0.0), TRUTH)
    assert p == pytest.approx(float(level_power_w(9.0, TRUTH)))


def test_climbing_costs_more_and_descending_gets_no_credit() -> None:
    """Climb adds m g v_z / eta; descent is charged as level flight."""
    level = flight_power_w((0.0, 0.0, 0.0), (0.0, 0.0), TRUTH)
    climb = flight_power_w((0.0, 0.0, 2.0), (0.0, 0.0), TRUTH)
    down = flight_power_w((0.0, 0.0, -1.5), (0.0, 0.0), TRUTH)
    assert climb - level == pytest.approx(TRUTH.mass_kg * 9.80665 * 2.0 / TRUTH.climb_efficiency)
    assert down == pytest.approx(level)


def test_obstacle_contains_inside_points_only() -> None:
    """A convex polygon holds its interior, not points beyond its edges."""
    ob = ConvexObstacle.from_polygon("B", [[0, 0], [10, 0], [10, 10], [0, 10]])
    assert ob.contains(5.0, 5.0)
    assert not ob.contains(10.5, 5.0)
    assert obstacle_hit((ob,), 5.0, 5.0) == "B"
    assert obstacle_hit((ob,), -1.0, 5.0) is None
