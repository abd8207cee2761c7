"""Our dialect XML: ids in a block no MAVLink dialect claims, no clash with pymavlink's XML."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pymavlink
import pytest

from missions.mavlink.regenerate import DIALECT_XML, pymavlink_xml_dir

# The whole block is ours, so the checks cover ids for messages not written yet.
OUR_IDS = range(65000, 65010)

# The allocation table from the comments in upstream MAVLink's message_definitions/v1.0/all.xml
# (mavlink/mavlink, plus the ArduPilot/mavlink copy that pymavlink ships): message-id ranges
# handed to dialects, reserved, or marked as the next to allocate. Copied here because the test
# cannot read upstream at run time.
ALLOCATED_MESSAGE_RANGES: list[tuple[str, int, int]] = [
    ("common", 300, 10000),
    ("ASLUAV", 8000, 8999),
    ("uAvionix", 10001, 10999),
    ("loweheiser", 10150, 10199),
    ("ardupilotmega", 11000, 11999),
    ("icarous", 42000, 42999),
    ("Herelink", 50000, 50099),
    ("ras_a", 51000, 51999),
    ("csAirLink", 52000, 52099),
    ("reserved (auturgy)", 52100, 52499),
    ("marsh", 52500, 52599),
    ("stemstudios", 52600, 52609),
    ("next to allocate", 52610, 52619),
    ("reserved (hamishwillee)", 53000, 53999),
    ("to allocate once below 53000 is full", 54000, 60000),
    ("next to allocate (ArduPilot copy: 52100 - ? < 60000)", 52100, 59999),
    ("storm32", 60000, 60049),
    ("AVSSUAS", 60050, 60099),
]


def _parse(path: Path) -> tuple[dict[int, str], set[str]]:
    root = ET.parse(path).getroot()
    messages = {int(m.get("id", "-1")): m.get("name", "") for m in root.iter("message")}
    enums = {e.get("name", "") for e in root.iter("enum")}
    return messages, enums


MessagesPerFile = dict[Path, dict[int, str]]


def _with_includes(path: Path, seen: MessagesPerFile | None = None) -> MessagesPerFile:
    """The messages of ``path`` and of every file it includes, recursively, per file. Includes
    resolve relative to the including file, as mavgen resolves them."""
    seen = {} if seen is None else seen
    path = path.resolve()
    if path not in seen:
        seen[path] = _parse(path)[0]
        for include in ET.parse(path).getroot().iter("include"):
            _with_includes(path.parent / (include.text or "").strip(), seen)
    return seen


def _installed_all_xml() -> MessagesPerFile:
    return _with_includes(pymavlink_xml_dir() / "all.xml")


def _shipped() -> list[Path]:
    return sorted(
        p
        for p in Path(pymavlink.__file__).resolve().parent.rglob("*.xml")
        if p.name != DIALECT_XML.name
    )


def test_our_messages_use_our_block() -> None:
    """Every message of ours has an id in OUR_IDS, and no two share one."""
    ids = [int(m.get("id", "-1")) for m in ET.parse(DIALECT_XML).getroot().iter("message")]
    assert len(ids) == len(set(ids)) >= 4
    assert all(i in OUR_IDS for i in ids)


def test_our_block_needs_mavlink2_and_fits_uint16() -> None:
    """Above MAVLink 1's 8-bit ids, and within 16 bits so uint16 message_id fields (for example
    MESSAGE_INTERVAL's) can name our messages; hence also within MAVLink 2's 24-bit msgid."""
    assert 255 < OUR_IDS[0] and OUR_IDS[-1] <= 0xFFFF


def test_include_walk_reaches_the_dialects_all_xml_pulls_in() -> None:
    """The walk follows nested includes (standard.xml comes only through common.xml), so the
    collision test below compares against every message all.xml defines."""
    names = {p.name for p in _installed_all_xml()}
    expected = {"common.xml", "standard.xml", "minimal.xml", "ardupilotmega.xml", "icarous.xml"}
    assert expected <= names


def test_our_block_collides_with_no_message_of_installed_all_xml() -> None:
    """No message id defined by pymavlink's all.xml or anything it includes is in our block."""
    taken = {
        i: f"{name} ({path.name})"
        for path, messages in _installed_all_xml().items()
        for i, name in messages.items()
    }
    assert {i: taken[i] for i in OUR_IDS if i in taken} == {}


@pytest.mark.parametrize(
    ("name", "first", "last"),
    ALLOCATED_MESSAGE_RANGES,
    ids=[name for name, _, _ in ALLOCATED_MESSAGE_RANGES],
)
def test_our_block_is_outside_upstream_allocation(name: str, first: int, last: int) -> None:
    """Our block shares no id with a range the upstream all.xml comments allocate or reserve."""
    assert OUR_IDS[-1] < first or last < OUR_IDS[0]


def test_allocation_table_covers_the_installed_all_xml_comments() -> None:
    """Every numeric message range in the installed all.xml's comments is in our table, so a
    pymavlink that ships a new allocation fails here until the table has it."""
    text = (pymavlink_xml_dir() / "all.xml").read_text()
    installed = {(int(a), int(b)) for a, b in re.findall(r"messages:\s*(\d+)\s*-\s*(\d+)", text)}
    assert installed
    assert installed <= {(first, last) for _, first, last in ALLOCATED_MESSAGE_RANGES}


def test_we_include_common() -> None:
    """The dialect builds on common.xml."""
    root = ET.parse(DIALECT_XML).getroot()
    assert [i.text for i in root.iter("include")] == ["common.xml"]


def test_pymavlink_ships_dialect_xml() -> None:
    """The name check has something to check against (common.xml among them)."""
    names = {p.name for p in _shipped()}
    assert {"common.xml", "ardupilotmega.xml", "all.xml"} <= names


@pytest.mark.parametrize("path", _shipped(), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_no_collision_with_shipped_xml(path: Path) -> None:
    """No XML shipped with pymavlink, including those all.xml leaves out (matrixpilot,
    paparazzi), uses our message ids, our message names or our enum names."""
    ours, our_enums = _parse(DIALECT_XML)
    theirs, their_enums = _parse(path)
    assert not set(ours) & set(theirs)
    assert not set(ours.values()) & set(theirs.values())
    assert not our_enums & their_enums
