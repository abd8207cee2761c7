"""Our dialect XML: ids in our range, and no clash with any XML shipped with pymavlink."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pymavlink
import pytest

from missions.mavlink.regenerate import DIALECT_XML

OUR_IDS = range(42100, 42110)


def _parse(path: Path) -> tuple[dict[int, str], set[str]]:
    root = ET.parse(path).getroot()
    messages = {int(m.get("id", "-1")): m.get("name", "") for m in root.iter("message")}
    enums = {e.get("name", "") for e in root.iter("enum")}
    return messages, enums


def _shipped() -> list[Path]:
    return sorted(
        p
        for p in Path(pymavlink.__file__).resolve().parent.rglob("*.xml")
        if p.name != DIALECT_XML.name
    )


def test_pymavlink_ships_dialect_xml() -> None:
    """The collision check has something to check against (common.xml among them)."""
    names = {p.name for p in _shipped()}
    assert {"common.xml", "ardupilotmega.xml", "all.xml"} <= names


def test_our_ids_are_in_our_range() -> None:
    """Every message of ours uses an id in 42100-42109."""
    messages, _ = _parse(DIALECT_XML)
    assert {"REPLAN_REQUEST", "REPLAN_STATUS", "LEG_BUDGETS"} <= set(messages.values())
    assert all(i in OUR_IDS for i in messages)


def test_we_include_common() -> None:
    """The dialect builds on common.xml."""
    root = ET.parse(DIALECT_XML).getroot()
    assert [i.text for i in root.iter("include")] == ["common.xml"]


@pytest.mark.parametrize("path", _shipped(), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_no_collision_with_shipped_xml(path: Path) -> None:
    """No shipped dialect uses our message ids, our message names or our enum names."""
    ours, our_enums = _parse(DIALECT_XML)
    theirs, their_enums = _parse(path)
    assert not set(ours) & set(theirs)
    assert not set(ours.values()) & set(theirs.values())
    assert not our_enums & their_enums
