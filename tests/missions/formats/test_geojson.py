"""GeoJSON for maps, readable back as a mission."""

from __future__ import annotations

import json

import pytest

from missions.commands import MavCmd
from missions.errors import MissionFormatError
from missions.formats import Format, dumps, loads, read_file
from tests.missions.formats.helpers import DATA, assert_same_document


def test_feature_collection_has_path_and_points() -> None:
    """The output is a FeatureCollection with a LineString path and Points in [lon, lat, alt]."""
    doc = read_file(DATA / "sample.plan")
    gj = json.loads(dumps(doc, Format.GEOJSON))
    assert gj["type"] == "FeatureCollection"
    roles = [f["properties"]["role"] for f in gj["features"]]
    assert roles.count("path") == 1 and roles.count("item") == len(doc.items)
    first = next(f for f in gj["features"] if f["properties"]["role"] == "item")
    assert first["geometry"]["coordinates"] == [doc.items[0].y, doc.items[0].x, doc.items[0].z]
    assert first["properties"]["command_name"] == "NAV_TAKEOFF"


def test_geojson_round_trip_keeps_everything() -> None:
    """plan -> geojson -> document keeps items, home, fence, rally and speeds."""
    doc = read_file(DATA / "sample.plan")
    assert_same_document(loads(dumps(doc, Format.GEOJSON), Format.GEOJSON, file="r.geojson"), doc)


def test_foreign_line_reads_as_waypoints() -> None:
    """A bare LineString (drawn on a map) becomes NAV_WAYPOINTs at its vertices, lat/lon swapped in."""
    doc = read_file(DATA / "line.geojson")
    assert [it.command for it in doc.items] == [MavCmd.NAV_WAYPOINT] * 3
    assert (doc.items[1].x, doc.items[1].y, doc.items[1].z) == (47.398, 8.546, 25.0)
    assert doc.items[2].z == 0.0 and doc.home is None


@pytest.mark.parametrize(("key", "value"),
                         [("kind", "scenario"), ("version", 2), ("version", True)])
def test_our_member_must_say_mission_version_1(key: str, value: object) -> None:
    """uav_replan.kind and .version are checked, as the YAML mission's are."""
    body = json.loads(dumps(read_file(DATA / "sample.plan"), Format.GEOJSON))
    body["uav_replan"][key] = value
    with pytest.raises(MissionFormatError, match=rf"uav_replan\.{key}"):
        loads(json.dumps(body), Format.GEOJSON, file="g.geojson")
