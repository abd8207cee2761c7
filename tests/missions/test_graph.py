"""The obstacle-aware resource graph."""

from __future__ import annotations

import numpy as np
import pytest

from missions.environment import Environment
from missions.geometry import inflate_convex, points_inside, segments_blocked
from missions.graph import UnreachableError, build_paths, leg_resources
from missions.performance import PLANNER_ESTIMATE, FlightCondition
from missions.trajectory import environment_nodes


@pytest.fixture(scope="module")
def nodes(urban_env: Environment):  # type: ignore[no-untyped-def]
    return environment_nodes(urban_env)


def test_every_leg_is_clear_of_every_inflated_obstacle(urban_env: Environment, nodes) -> None:  # type: ignore[no-untyped-def]
    """No segment of any shortest path between any two nodes enters an inflated obstacle."""
    starts, ends, _ = nodes.paths.segments()
    a, b = starts[:, :2], ends[:, :2]
    for poly in urban_env.inflated_obstacles():
        assert not segments_blocked(a, b, poly).any()


def test_no_leg_is_shorter_than_the_straight_line(nodes) -> None:  # type: ignore[no-untyped-def]
    """Each path is at least as long as the straight line between its ends."""
    pos = nodes.positions_enu_m
    straight = np.linalg.norm(pos[:, None, :2] - pos[None, :, :2], axis=-1)
    assert np.all(nodes.paths.horizontal_m >= straight - 1e-6)


def test_some_legs_detour_around_buildings(nodes) -> None:  # type: ignore[no-untyped-def]
    """The environment's obstacles actually bend some paths (the graph is not trivial)."""
    pos = nodes.positions_enu_m
    straight = np.linalg.norm(pos[:, None, :2] - pos[None, :, :2], axis=-1)
    assert np.sum(nodes.paths.horizontal_m > straight + 1.0) > 100


def test_wind_makes_resources_directed(nodes) -> None:  # type: ignore[no-untyped-def]
    """With wind, r_ij != r_ji for energy while distance stays symmetric."""
    legs = leg_resources(nodes.paths, PLANNER_ESTIMATE, FlightCondition(wind_east_m_s=4.0))
    assert np.allclose(legs.distance_m, legs.distance_m.T)
    assert not np.allclose(legs.energy_wh, legs.energy_wh.T, rtol=1e-3)


def test_node_inside_obstacle_is_refused(urban_env: Environment) -> None:
    """A node inside an inflated obstacle cannot be joined: a clear error names it."""
    b = urban_env.obstacles()[0].footprint_enu_m.mean(axis=0)
    pos = np.array([[urban_env.base.east_m, urban_env.base.north_m, 30.0], [b[0], b[1], 30.0]])
    with pytest.raises(UnreachableError, match="INSIDE"):
        build_paths(urban_env, ("BASE", "INSIDE"), pos)


def test_inflation_contains_the_footprint_with_margin() -> None:
    """Every point within the margin of a square lies inside its inflated polygon."""
    square = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], dtype=float)
    inflated = inflate_convex(square, 2.0)
    ring = np.array([[-1.9, 5], [11.9, 5], [5, -1.9], [5, 11.9], [-1.3, -1.3]])
    assert points_inside(ring, inflated).all()
    assert not points_inside(np.array([[-2.1, 5.0]]), inflated).any()


def _hover_to_base(env: Environment) -> tuple:  # type: ignore[type-arg]
    wp = env.waypoints[0]
    pos = np.array([[wp.east_m, wp.north_m, 40.0], env.base.enu_m])
    return build_paths(env, ("HOVER", env.base.id), pos), pos


def test_a_landing_leg_is_costed_as_transit_then_descent(urban_env: Environment) -> None:
    """Into the base the vehicle flies at its altitude, then descends (NAV_LAND): the leg's time is
    the level transit plus the whole descent, not the longer of the two."""
    paths, pos = _hover_to_base(urban_env)
    legs = leg_resources(paths, PLANNER_ESTIMATE, FlightCondition())
    level = paths.horizontal_m[0, 1] / PLANNER_ESTIMATE.cruise_speed_m_s
    descent = 40.0 / PLANNER_ESTIMATE.descent_speed_m_s
    assert legs.time_s[0, 1] == pytest.approx(level + descent, rel=1e-9)


def test_a_landing_path_keeps_its_altitude_until_the_base(urban_env: Environment) -> None:
    """Every bend of a leg into the base is at the start's altitude; only the base is on the ground."""
    paths, _ = _hover_to_base(urban_env)
    path = paths.path(0, 1)
    assert np.all(path[:-1, 2] == 40.0) and path[-1, 2] == urban_env.base.alt_m


def test_a_take_off_leg_climbs_first(urban_env: Environment) -> None:
    """Out of the base the vehicle climbs straight up (NAV_TAKEOFF), then flies level."""
    paths, _ = _hover_to_base(urban_env)
    climb = 40.0 / PLANNER_ESTIMATE.climb_speed_m_s
    level = paths.horizontal_m[1, 0] / PLANNER_ESTIMATE.cruise_speed_m_s
    legs = leg_resources(paths, PLANNER_ESTIMATE, FlightCondition())
    assert legs.time_s[1, 0] == pytest.approx(level + climb, rel=1e-9)
    assert np.all(paths.path(1, 0)[1:, 2] == 40.0)
