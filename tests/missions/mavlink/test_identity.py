"""The MAVLink ids uav-replan uses, and the checks on ids an operator sets."""

from __future__ import annotations

import argparse

import pytest

from missions.mavlink.identity import (
    AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID, QGC_COMPONENT_ID, check_id, parse_id,
)


def test_the_gcs_is_the_path_planner_not_a_ground_station_component() -> None:
    """255/195 (MAV_COMP_ID_PATHPLANNER), never QGroundControl's 190; the agent is 191."""
    assert (GCS_SYSTEM_ID, GCS_COMPONENT_ID, AGENT_COMPONENT_ID) == (255, 195, 191)
    assert GCS_COMPONENT_ID != QGC_COMPONENT_ID


@pytest.mark.parametrize("value", [1, 255])
def test_the_ends_of_the_range_are_ids(value: int) -> None:
    """1 and 255 pass unchanged."""
    assert check_id(value) == value


@pytest.mark.parametrize("value", [0, 256, -1, True, 1.0, "7"])
def test_anything_else_is_refused_with_the_value(value: object) -> None:
    """0, 256, bools, floats and strings are not ids; the message shows the value."""
    with pytest.raises(ValueError, match=r"1\.\.255 \(got " + repr(value).replace(".", r"\.")):
        check_id(value)


@pytest.mark.parametrize("text", ["0", "256", "x", ""])
def test_a_bad_flag_value_is_an_argparse_type_error(text: str) -> None:
    """parse_id hands argparse an error with the text as typed."""
    with pytest.raises(argparse.ArgumentTypeError, match=repr(text)):
        parse_id(text)
