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
        (MissionItem(command=MavCmd.DO_CHANGE_SPEED, frame=MavFrame.MISSION, param2=150.0), "items[0].param2"),
        (MissionItem(command=MavCmd.NAV_WAYPOINT, x=47.0, y=8.0, z=1e308), "items[0].alt"),
        (MissionItem(command=MavCmd.NAV_WAYPOINT, x=47.0, y=8.0, z=-1e4), "items[0].alt"),
        (MissionItem(command=MavCmd.NAV_WAYPOINT, param1=-5.0, x=47.0, y=8.0), "items[0].param1"),
        (MissionItem(command=MavCmd.NAV_LOITER_TIME, param1=1e9, x=47.0, y=8.0), "items[0].param1"),
        (MissionItem(command=MavCmd.NAV_WAYPOINT, param3=1e39, x=47.0, y=8.0), "items[0].param3"),
        (MissionItem(command=MavCmd.NAV_WAYPOINT, frame=MavFrame.LOCAL_NED, x=3e5, y=0.0), "items[0].x"),
        (MissionItem(command=MavCmd.NAV_WAYPOINT, frame=MavFrame.LOCAL_NED, x=0.0, y=0.0, z=2e4), "items[0].z"),
        (MissionItem(command=MavCmd.DO_CHANGE_SPEED, frame=MavFrame.MISSION, x=2.0**31), "items[0].x"),
    ],
)
def test_bad_item_is_a_problem(item: MissionItem, field: str) -> None:
    """Out-of-range positions, jumps to nowhere or to itself, and negative speeds are problems."""
    found = problems(_with_items(item), file="m.yaml")
    assert [p.field for p in found] == [field]


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"cruise_speed_m_s": -1e308}, "cruise_speed_m_s"),
        ({"cruise_speed_m_s": 0.0}, "cruise_speed_m_s"),
        ({"hover_speed_m_s": 101.0}, "hover_speed_m_s"),
    ],
)
def test_plan_speed_out_of_range_is_a_problem(change: dict[str, float], field: str) -> None:
    """Plan speeds must be > 0 and at most 100 m/s."""
    doc = dataclasses.replace(read_file(DATA / "sample.yaml"), **change)
    assert [p.field for p in problems(doc, file="m.yaml")] == [field]


def test_home_altitude_out_of_range_is_a_problem() -> None:
    """A home 1e308 m above sea level is a problem naming home.alt_amsl_m."""
    doc = read_file(DATA / "sample.yaml")
    high = dataclasses.replace(doc.mission.home, alt_amsl_m=1e308)
    doc = dataclasses.replace(doc, mission=Mission(items=doc.items, home=high))
    assert [p.field for p in problems(doc, file="m.yaml")] == ["home.alt_amsl_m"]


def test_rally_altitude_out_of_range_is_a_problem() -> None:
    doc = read_file(DATA / "sample.yaml")
    doc = dataclasses.replace(doc, rally=(dataclasses.replace(doc.rally[0], alt_rel_m=1e308),))
    assert [p.field for p in problems(doc, file="m.yaml")] == ["rally[0].alt_rel_m"]


def test_fence_circle_too_large_is_a_problem() -> None:
    doc = read_file(DATA / "sample.yaml")
    circle = dataclasses.replace(doc.fence.circles[0], radius_m=1e9)
    doc = dataclasses.replace(doc, fence=dataclasses.replace(doc.fence, circles=(circle,)))
    assert [p.field for p in problems(doc, file="m.yaml")] == ["fence.circles[0].radius_m"]


def test_an_empty_mission_is_a_problem() -> None:
    """No items is a problem that names --allow-empty."""
    found = problems(_with_items(), file="m.yaml")
    assert [p.field for p in found] == ["items"] and "--allow-empty" in str(found[0])


def test_an_empty_mission_is_accepted_when_asked_for() -> None:
    assert problems(_with_items(), file="m.yaml", allow_empty=True) == []


@pytest.mark.parametrize("geometry", [None, {"type": "Polygon", "coordinates": [
    [[8.5, 47.3], [8.6, 47.3], [8.6, 47.4], [8.5, 47.3]]]}])
def test_a_geojson_without_items_or_a_line_is_empty(geometry: object) -> None:
    """A collection of only a Polygon, or of null geometry, reads as no items: a problem."""
    import json

    text = json.dumps({"type": "FeatureCollection",
                       "features": [{"type": "Feature", "properties": {}, "geometry": geometry}]})
    found = problems(loads(text, Format.GEOJSON, file="g.geojson"), file="g.geojson")
    assert [p.field for p in found] == ["items"]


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
