"""Problems in well-formed files: what validate lists and convert refuses."""

from __future__ import annotations

import dataclasses

import pytest

from missions.commands import MavCmd, MavFrame
from missions.errors import MissionFormatError
from missions.formats import Format, loads, prepare, problems, read_file
from missions.mission import Mission, MissionItem
from tests.missions.formats.helpers import DATA


def _with_items(*items: MissionItem) -> object:
    doc = read_file(DATA / "sample.yaml")
    return dataclasses.replace(doc, mission=Mission(items=items, home=doc.home))


def test_sample_files_have_no_problems() -> None:
    """The shipped samples are clean."""
    for name in ("sample.plan", "sample.yaml"):
        assert problems(read_file(DATA / name), file=name) == []


@pytest.mark.parametrize(
    ("item", "field"),
    [
        (MissionItem(command=MavCmd.NAV_WAYPOINT, x=95.0, y=8.0, z=10.0), "items[0].lat/lon"),
        (MissionItem(command=MavCmd.NAV_WAYPOINT, x=float("nan"), y=8.0), "items[0].x/y"),
        (MissionItem(command=MavCmd.DO_JUMP, frame=MavFrame.MISSION, param1=7.0), "items[0].param1"),
        (MissionItem(command=MavCmd.DO_JUMP, frame=MavFrame.MISSION, param1=1.0), "items[0].param1"),
        (MissionItem(command=MavCmd.DO_CHANGE_SPEED, frame=MavFrame.MISSION, param2=-3.0), "items[0].param2"),
    ],
)
def test_bad_item_is_a_problem(item: MissionItem, field: str) -> None:
    """Out-of-range positions, jumps to nowhere or to itself, and negative speeds are problems."""
    found = problems(_with_items(item), file="m.yaml")
    assert [p.field for p in found] == [field]


def test_problem_names_the_item_line() -> None:
    """A problem in a YAML file points at the line of the item's entry."""
    text = (DATA / "sample.yaml").read_text().replace("lat_deg: -35.36398765", "lat_deg: -95.36398765")
    found = problems(loads(text, Format.YAML, file="p.yaml"), file="p.yaml")
    assert len(found) == 1
    assert text.splitlines()[found[0].line - 1].strip() == "- command: NAV_WAYPOINT"


def test_convert_refuses_a_problem() -> None:
    """prepare raises the first problem, so no writer sees an unflyable mission."""
    with pytest.raises(MissionFormatError, match="latitude"):
        prepare(_with_items(MissionItem(command=16, x=-91.0, y=0.0)), Format.PLAN, file="m.yaml")


def test_missing_home_needs_origin() -> None:
    """A mission without home cannot become a .waypoints file unless an origin is given."""
    doc = read_file(DATA / "line.geojson")
    with pytest.raises(MissionFormatError, match="--origin"):
        prepare(doc, Format.WAYPOINTS, file="line.geojson")
    from missions.mission import GeoPoint

    origin = GeoPoint(lat_deg=47.0, lon_deg=8.0, alt_amsl_m=400.0)
    assert prepare(doc, Format.WAYPOINTS, file="line.geojson", origin=origin).home == origin
