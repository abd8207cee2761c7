"""QGC WPL 110 (.waypoints) reading and writing, and pymavlink's mavwp as a real consumer."""

from __future__ import annotations

import math
import os
from pathlib import Path

import pytest

from missions.errors import MissionFormatError
from missions.formats import Format, dumps, loads, prepare, read_file
from missions.formats.document import same_float
from tests.missions.formats.helpers import DATA, assert_same_items

os.environ.setdefault("MAVLINK20", "1")

GOOD = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.1\t8.1\t400\t1\n1\t0\t3\t16\t0\t0\t0\tnan\t47.12345678\t8.12345678\t20\t1\n"


def _sample_mission_only() -> object:
    return prepare(read_file(DATA / "sample.plan"), Format.WAYPOINTS, file="s", lossy=True)


def test_line_zero_is_home() -> None:
    """Line 0 becomes the home, not an item."""
    doc = loads(GOOD, Format.WAYPOINTS, file="g.waypoints")
    assert doc.home is not None and doc.home.alt_amsl_m == 400.0
    assert len(doc.items) == 1 and math.isnan(doc.items[0].param4)


def test_every_line_has_twelve_tab_fields() -> None:
    """Each written line has exactly 12 tab-separated fields, home first."""
    text = dumps(_sample_mission_only(), Format.WAYPOINTS)
    lines = text.splitlines()
    assert lines[0] == "QGC WPL 110"
    assert all(len(line.split("\t")) == 12 for line in lines[1:])
    assert lines[1].split("\t")[:4] == ["0", "1", "0", "16"]


def test_coordinates_round_trip_exactly() -> None:
    """Lat/lon are written so they read back as the same doubles (well past 1e-7 degrees)."""
    doc = _sample_mission_only()
    back = loads(dumps(doc, Format.WAYPOINTS), Format.WAYPOINTS, file="b.waypoints")
    assert_same_items(doc, back)
    assert back.home == doc.home


@pytest.mark.parametrize(
    ("line", "field", "problem"),
    [
        ("1\t0\t3\t16\t0\t0\t0\t0\t47\t8\t20", "line", "exactly 12"),
        ("1 0 3 16 0 0 0 0 47 8 20 1", "line", "separated by tabs"),
        ("2\t0\t3\t16\t0\t0\t0\t0\t47\t8\t20\t1", "index", "must be 1"),
        ("1\t0\t3\tx16\t0\t0\t0\t0\t47\t8\t20\t1", "command", "integer"),
        ("1\t0\t3\t16\t0\t0\t0\tinf\t47\t8\t20\t1", "param4", "finite"),
        ("1\t0\t3\t16\t0\t0\t0\t0\tnan\t8\t20\t1", "x", "coordinate"),
        ("1\t2\t3\t16\t0\t0\t0\t0\t47\t8\t20\t1", "current", "0..1"),
    ],
)
def test_bad_line_is_refused_with_its_line_number(line: str, field: str, problem: str) -> None:
    """A malformed item line names line 3 of the file (after header and home) and the field."""
    text = GOOD.splitlines()[0] + "\n" + GOOD.splitlines()[1] + "\n" + line + "\n"
    with pytest.raises(MissionFormatError, match=problem) as exc:
        loads(text, Format.WAYPOINTS, file="bad.waypoints")
    assert (exc.value.line, exc.value.field) == (3, field)
    assert str(exc.value).startswith(f"bad.waypoints:3: {field}: ")


def test_wrong_header_is_refused() -> None:
    """Only QGC WPL 110 is read; the error is on line 1."""
    with pytest.raises(MissionFormatError) as exc:
        loads(GOOD.replace("110", "120"), Format.WAYPOINTS, file="h.waypoints")
    assert exc.value.line == 1 and exc.value.field == "header"


def test_home_must_be_a_position() -> None:
    """An out-of-range home latitude on line 0 is refused at line 2 of the file."""
    bad = GOOD.replace("47.1\t8.1", "147.1\t8.1")
    with pytest.raises(MissionFormatError) as exc:
        loads(bad, Format.WAYPOINTS, file="h.waypoints")
    assert (exc.value.line, exc.value.field) == (2, "home")


def test_fence_needs_lossy_to_go_to_waypoints() -> None:
    """.waypoints cannot carry a geofence or rally points: refused unless --lossy."""
    with pytest.raises(MissionFormatError, match="--lossy"):
        prepare(read_file(DATA / "sample.plan"), Format.WAYPOINTS, file="s")


def test_mavwp_loads_our_file_item_for_item(tmp_path: Path) -> None:
    """pymavlink's MAVWPLoader reads our .waypoints with the same seq, frame, command and values."""
    from pymavlink import mavwp

    doc = _sample_mission_only()
    path = tmp_path / "m.waypoints"
    path.write_text(dumps(doc, Format.WAYPOINTS))
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(doc.items) + 1
    home = loader.wp(0)
    assert (home.x, home.y, home.z) == (doc.home.lat_deg, doc.home.lon_deg, doc.home.alt_amsl_m)
    for seq, item in enumerate(doc.items, start=1):
        wp = loader.wp(seq)
        assert (wp.seq, wp.frame, wp.command, wp.autocontinue) == (seq, item.frame, item.command, 1)
        ours = item.params()
        theirs = (wp.param1, wp.param2, wp.param3, wp.param4, wp.x, wp.y, wp.z)
        assert all(same_float(a, b) for a, b in zip(ours, theirs, strict=True)), (seq, ours, theirs)
