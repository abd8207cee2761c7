"""ItemRow <-> MISSION_ITEM_INT / MISSION_ITEM through a real pack and parse."""

from __future__ import annotations

import math
from typing import Any

import pytest

from missions.commands import MavFrame
from missions.items import ItemRow
from missions.mavlink import codec
from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID


def through_the_wire(msg: codec.Message) -> Any:
    tx = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    rx = mavlink.MAVLink(None, srcSystem=GCS_SYSTEM_ID, srcComponent=GCS_COMPONENT_ID)
    (got,) = rx.parse_buffer(bytearray(msg.pack(tx))) or []
    return got


def row(frame: int, *, x: int, y: int, z: float = 12.5, mission_type: int = 0) -> ItemRow:
    return ItemRow(
        seq=3,
        frame=frame,
        command=16,
        current=0,
        autocontinue=1,
        param1=2.0,
        param2=math.nan,
        param3=0.0,
        param4=-45.0,
        x=x,
        y=y,
        z=z,
        mission_type=mission_type,
    )


def test_item_int_round_trip_keeps_every_field() -> None:
    """A row survives MISSION_ITEM_INT pack/parse unchanged, NaN and mission type included."""
    original = row(
        MavFrame.GLOBAL_RELATIVE_ALT_INT, x=-473_977_420, y=1_799_999_999, mission_type=2
    )
    msg = codec.row_to_item_int(original, target_system=GCS_SYSTEM_ID,
                                target_component=GCS_COMPONENT_ID)
    back = codec.item_int_to_row(through_the_wire(msg))
    assert back.same_content(original) and back.current == original.current


@pytest.mark.parametrize(
    ("frame", "x", "expected_deg_or_m"),
    [
        (MavFrame.GLOBAL_RELATIVE_ALT, 473_977_420, 47.397742),
        (MavFrame.LOCAL_NED, 123_456, 12.3456),
    ],
)
def test_legacy_item_uses_frame_units(frame: int, x: int, expected_deg_or_m: float) -> None:
    """MISSION_ITEM carries x in degrees for global frames and metres for local ones."""
    msg = codec.row_to_item_float(row(frame, x=x, y=0), target_system=GCS_SYSTEM_ID,
                                  target_component=GCS_COMPONENT_ID)
    got = through_the_wire(msg)
    assert got.get_type() == "MISSION_ITEM"
    assert got.x == pytest.approx(expected_deg_or_m, rel=1e-6)


@pytest.mark.parametrize(
    ("system", "component", "expected"),
    [(1, 1, True), (2, 1, False), (1, 2, False), (None, None, True)],
)
def test_addressing(system: int | None, component: int | None, expected: bool) -> None:
    """A message for 1/1 is for 1/1 (or for anyone when no ids are given), not for 2/1 or 1/2."""
    msg = codec.count(1, 0, target_system=1, target_component=1)
    assert codec.addressed_to(msg, system, component) is expected


def test_broadcast_is_for_everyone() -> None:
    """Target 0/0 reaches every system and component."""
    msg = codec.request_list(0, target_system=0, target_component=0)
    assert codec.addressed_to(msg, 7, 191)
