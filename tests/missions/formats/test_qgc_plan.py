"""QGC .plan reading and writing."""

from __future__ import annotations

import json
import math

import pytest

from missions.commands import MavCmd
from missions.errors import MissionFormatError
from missions.formats import Format, dumps, loads, prepare, read_file
from missions.items import Flavour
from tests.missions.formats.helpers import DATA, json_equal


def test_plan_to_plan_keeps_every_key() -> None:
    """Reading and writing the sample plan gives back the same JSON, fence and rally included."""
    text = (DATA / "sample.plan").read_text()
    again = dumps(loads(text, Format.PLAN, file="sample.plan"), Format.PLAN)
    assert json_equal(json.loads(again), json.loads(text))


def test_null_param_reads_as_nan_and_writes_as_null() -> None:
    """QGC saves NaN as null: yaw NaN ("keep heading") must not become 0 (north)."""
    doc = read_file(DATA / "sample.plan")
    assert math.isnan(doc.items[1].param4)
    assert json.loads(dumps(doc, Format.PLAN))["mission"]["items"][1]["params"][3] is None


def test_firmware_type_sets_flavour() -> None:
    """firmwareType 3 (ArduPilot) reads as the ardupilot flavour; 12 as px4."""
    text = (DATA / "sample.plan").read_text().replace('"firmwareType": 12', '"firmwareType": 3')
    assert loads(text, Format.PLAN, file="a.plan").flavour is Flavour.ARDUPILOT
    assert read_file(DATA / "sample.plan").flavour is Flavour.PX4


def test_flavour_option_rewrites_firmware_type() -> None:
    """Converting with an explicit flavour writes that autopilot's firmwareType."""
    doc = prepare(read_file(DATA / "sample.plan"), Format.PLAN, file="s", flavour="ardupilot")
    assert json.loads(dumps(doc, Format.PLAN))["mission"]["firmwareType"] == 3


def _plan_with_jump_ids(ids: list[int], jump_target: int) -> str:
    items = [
        {"type": "SimpleItem", "command": 16, "frame": 3, "autoContinue": True, "doJumpId": i,
         "params": [0, 0, 0, None, 47.0 + n / 1000, 8.0, 10]}
        for n, i in enumerate(ids)
    ]
    items.append({"type": "SimpleItem", "command": 177, "frame": 2, "autoContinue": True,
                  "doJumpId": max(ids) + 1, "params": [jump_target, 2, 0, 0, 0, 0, 0]})
    plan = {"fileType": "Plan", "version": 1, "mission": {
        "version": 2, "firmwareType": 12, "plannedHomePosition": [47.0, 8.0, 400.0], "items": items}}
    return json.dumps(plan)


def test_do_jump_maps_do_jump_id_to_item_number() -> None:
    """A DO_JUMP to doJumpId 20 (the second item) reads as item number 2 and writes back as 20."""
    doc = loads(_plan_with_jump_ids([10, 20, 30], 20), Format.PLAN, file="j.plan")
    assert doc.items[3].command == MavCmd.DO_JUMP and doc.items[3].param1 == 2.0
    back = json.loads(dumps(doc, Format.PLAN))["mission"]["items"][3]["params"][0]
    assert back == 20
    wpl = dumps(prepare(doc, Format.WAYPOINTS, file="j.plan"), Format.WAYPOINTS)
    assert wpl.splitlines()[5].split("\t")[4] == "2.0"


def test_do_jump_to_unknown_id_is_located() -> None:
    """A DO_JUMP to a doJumpId no item has is refused, naming the line of the jump's params."""
    text = json.dumps(json.loads(_plan_with_jump_ids([1, 2], 9)), indent=4)
    with pytest.raises(MissionFormatError) as exc:
        loads(text, Format.PLAN, file="j.plan")
    line = text.splitlines()[exc.value.line - 1]
    assert '"params"' in line and "DO_JUMP" in str(exc.value)


def _survey_plan() -> str:
    plan = json.loads((DATA / "sample.plan").read_text())
    survey = {"type": "ComplexItem", "complexItemType": "survey", "version": 5,
              "TransectStyleComplexItem": {"CameraCalc": {"DistanceToSurface": 50}},
              "polygonPoints": [[47.39, 8.54], [47.391, 8.541], [47.392, 8.54]]}
    plan["mission"]["items"].insert(2, survey)
    return json.dumps(plan, indent=4)


def test_complex_item_kept_verbatim_in_place() -> None:
    """A survey item survives .plan -> .plan unchanged and at the same position."""
    text = _survey_plan()
    again = json.loads(dumps(loads(text, Format.PLAN, file="s.plan"), Format.PLAN))
    assert json_equal(again, json.loads(text))


@pytest.mark.parametrize("target", [Format.WAYPOINTS, Format.YAML, Format.GEOJSON])
def test_complex_item_refused_for_other_formats(target: Format) -> None:
    """Converting a plan with a survey to a format that cannot carry it says so and why."""
    doc = loads(_survey_plan(), Format.PLAN, file="s.plan")
    with pytest.raises(MissionFormatError, match="complex item \\(survey\\)"):
        prepare(doc, target, file="s.plan", lossy=True)


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ('"command": 178', '"command": "178"', "mission.items[2].command"),
        ('"frame": 2,', '"frame": -1,', "mission.items[2].frame"),
        ('[1, 8.5, -1, 0, 0, 0, 0]', '[1, 8.5, -1, 0, 0, 0]', "mission.items[2].params"),
        ('"fileType": "Plan"', '"fileType": "Mission"', "fileType"),
        ('"radius": 35.5', '"radius": true', "geoFence.circles[0].circle.radius"),
    ],
)
def test_malformed_field_names_its_line(old: str, new: str, field: str) -> None:
    """Each structural error names the field and the line where the bad value is written."""
    text = (DATA / "sample.plan").read_text()
    assert old in text
    bad = text.replace(old, new, 1)
    with pytest.raises(MissionFormatError) as exc:
        loads(bad, Format.PLAN, file="bad.plan")
    assert exc.value.field == field
    key = field.rsplit(".", 1)[-1].split("[")[0]
    assert f'"{key}"' in bad.splitlines()[exc.value.line - 1]


def test_json_syntax_error_has_line() -> None:
    """Truncated JSON reports the line json stopped at."""
    text = (DATA / "sample.plan").read_text()
    with pytest.raises(MissionFormatError) as exc:
        loads(text[: len(text) // 2], Format.PLAN, file="t.plan")
    assert exc.value.field == "json" and exc.value.line is not None and exc.value.line > 1


def test_nan_literal_is_refused() -> None:
    """Python's json reads NaN literals; QGC files use null, so NaN is an error with a location."""
    text = (DATA / "sample.plan").read_text().replace("[0, 0, 0, null, 47.3977419", "[0, 0, 0, NaN, 47.3977419")
    with pytest.raises(MissionFormatError, match="must be a number"):
        loads(text, Format.PLAN, file="n.plan")
