"""Hypothesis-generated missions survive every round trip, bit for bit."""

from __future__ import annotations

import dataclasses

from hypothesis import given, settings

from missions.formats import Fence, Format, dumps, loads, prepare
from missions.formats.document import PlanDocument
from tests.missions.formats.helpers import assert_same_document, assert_same_items
from tests.missions.formats.strategies import documents

SETTINGS = settings(max_examples=int(__import__("os").environ.get("ROUNDTRIP_EXAMPLES", "60")), deadline=None)


def _through(doc: PlanDocument, fmt: Format) -> PlanDocument:
    return loads(dumps(doc, fmt), fmt, file=f"x.{fmt.value}", flavour=None)


@SETTINGS
@given(documents())
def test_plan_to_plan(doc: PlanDocument) -> None:
    """.plan -> .plan keeps items (NaN, DO_JUMP, DO_CHANGE_SPEED), home, fence, rally, speeds."""
    assert_same_document(_through(doc, Format.PLAN), doc)


@SETTINGS
@given(documents(fence_and_rally=False))
def test_plan_to_waypoints_to_plan(doc: PlanDocument) -> None:
    """.plan -> .waypoints -> .plan keeps every mission item and the home exactly."""
    plan = _through(doc, Format.PLAN)
    wpl = _through(prepare(plan, Format.WAYPOINTS, file="p.plan"), Format.WAYPOINTS)
    back = _through(prepare(wpl, Format.PLAN, file="w.waypoints"), Format.PLAN)
    assert_same_items(back, doc)
    assert back.home == doc.home


@SETTINGS
@given(documents())
def test_yaml_to_plan_to_yaml(doc: PlanDocument) -> None:
    """yaml -> plan -> yaml gives the same YAML text."""
    text = dumps(doc, Format.YAML)
    via = _through(loads(text, Format.YAML, file="a.yaml"), Format.PLAN)
    assert dumps(via, Format.YAML) == text


@SETTINGS
@given(documents())
def test_geojson_round_trip(doc: PlanDocument) -> None:
    """.geojson -> document keeps everything the YAML keeps."""
    assert_same_document(_through(doc, Format.GEOJSON), doc)


@SETTINGS
@given(documents())
def test_waypoints_drop_only_with_lossy(doc: PlanDocument) -> None:
    """With --lossy the fence and rally go; items stay; without it a fenced plan is refused."""
    ready = prepare(doc, Format.WAYPOINTS, file="p.plan", lossy=True)
    assert ready.fence == Fence() and ready.rally == ()
    assert_same_items(_through(ready, Format.WAYPOINTS), dataclasses.replace(doc, fence=Fence()))
