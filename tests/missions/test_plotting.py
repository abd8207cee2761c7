"""The map pieces: every kind of mark in the legend, wind and direction of travel drawn."""

from __future__ import annotations

import numpy as np
import pytest

from missions.plotting import (ALTERNATE_LABEL, BASE_LABEL, CLEARANCE_LABEL, LOW_BUILDING_LABEL,
                               OBSTACLE_LABEL, ORIGINAL_LABEL, direction_arrows, draw_environment,
                               draw_scenario_wind, plt, wind_label)
from missions.scenario import Scenario


def test_every_kind_of_environment_mark_is_in_the_legend_once(default_scenario: Scenario) -> None:
    fig, ax = plt.subplots()
    draw_environment(ax, default_scenario.environment, originals=default_scenario.waypoint_ids)
    labels = ax.get_legend_handles_labels()[1]
    plt.close(fig)
    assert sorted(labels) == sorted([OBSTACLE_LABEL, LOW_BUILDING_LABEL, CLEARANCE_LABEL,
                                     ORIGINAL_LABEL, ALTERNATE_LABEL, BASE_LABEL])


def test_direction_arrows_point_the_way_the_path_is_flown() -> None:
    path = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, -50.0]])
    arrows = direction_arrows(path, count=3)
    headings = [tuple(np.sign(tip - tail)) for tail, tip in arrows]
    assert headings == [(1.0, 0.0), (1.0, 0.0), (0.0, -1.0)]


def test_direction_arrows_sit_evenly_along_the_path() -> None:
    arrows = direction_arrows(np.array([[0.0, 0.0], [60.0, 0.0]]), count=3)
    assert [float(tip[0]) for _, tip in arrows] == pytest.approx([10.0, 30.0, 50.0])


def test_a_path_of_no_length_has_no_arrows() -> None:
    assert direction_arrows(np.array([[5.0, 5.0], [5.0, 5.0]])) == []


def test_the_wind_label_gives_speed_and_the_direction_it_blows_from() -> None:
    assert wind_label(3.71, 610.0) == "wind 3.7 m/s from 250°"


def test_the_scenarios_wind_arrow_points_downwind(default_scenario: Scenario) -> None:
    """Wind *from* 250 degrees blows toward 70: east and a little north."""
    fig, ax = plt.subplots()
    draw_scenario_wind(ax, default_scenario)
    inset = ax.child_axes[0]
    arrow = next(a for a in inset.texts if getattr(a, "arrow_patch", None) is not None)
    (x0, y0), (x1, y1) = arrow.xyann, arrow.xy
    texts = [t.get_text() for t in inset.texts]
    plt.close(fig)
    assert default_scenario.wind.from_deg == pytest.approx(250.0)
    assert x1 - x0 > 0 and y1 - y0 > 0 and (x1 - x0) > (y1 - y0)
    assert any(t.startswith("wind ") and t.endswith("from 250°") for t in texts)
