"""Trajectories: estimated flight times, T's path points, the ordering rule."""

from __future__ import annotations

import numpy as np
import pytest

from missions.loader import load_scenario, scenario_names
from missions.report import trajectory_reports
from missions.trajectory import (
    TrajectoryIndex, environment_nodes, original_route_ids, resample_path, route_polyline,
)


@pytest.mark.parametrize("name", scenario_names())
def test_every_trajectory_takes_19_to_22_minutes(name: str) -> None:
    """In each shipped scenario's wind, every trajectory's estimate lies in 19-22 min."""
    for rep in trajectory_reports(load_scenario(name)):
        assert 19 * 60 <= rep.estimate.time_s <= 22 * 60, (rep.name, rep.estimate.time_s)


def test_path_points_are_5_to_40_m_apart(default_scenario) -> None:  # type: ignore[no-untyped-def]
    """T's path points are at most 40 m apart, and never closer than 5 m except at the end."""
    nodes = environment_nodes(default_scenario.environment)
    pts = resample_path(route_polyline(nodes, original_route_ids(default_scenario)))
    gaps = np.linalg.norm(np.diff(pts[:, :2], axis=0), axis=1)
    assert gaps.max() <= 40.0 + 1e-9
    assert gaps[:-1].min() >= 5.0 - 1e-9


def test_projection_orders_points_along_t() -> None:
    """Points beside an L-shaped T are ranked by how far along T they project."""
    t = TrajectoryIndex(path_points_enu_m=np.array([[0, 0, 0], [100, 0, 0], [100, 100, 0.0]]))
    pts = np.array([[50, 5, 0], [95, 60, 0], [10, -3, 0.0]])
    assert np.argsort(t.arc_position_m(pts)).tolist() == [2, 0, 1]
    assert t.distance_m(pts) == pytest.approx([5.0, 5.0, 3.0])


def test_resampling_a_path_too_long_to_sample_is_refused() -> None:
    """A 1e12 m leg is refused at once instead of built 40 m at a time (2.5e10 points)."""
    from missions.errors import MissionsError

    with pytest.raises(MissionsError, match="more than 1000000 points"):
        resample_path(np.array([[0.0, 0.0, 30.0], [1e12, 0.0, 30.0]]))
