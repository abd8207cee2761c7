"""The one place that turns ItemRow into mission-protocol messages and back.

Both state machines build every message they send here, with the generated dialect, so a link
only has to call ``mav.send(msg)``. Received values are kept exactly as they came off the wire:
params and z are already float32 there, NaN included, and are not rounded again.
"""

from __future__ import annotations

from typing import Any

from missions.items import ItemRow, row_to_item
from missions.mavlink import uav_replan_dialect as mavlink

Message = mavlink.MAVLink_message
# Generated message classes set their fields as plain attributes, so a handler that reads
# ``msg.seq`` off the base type cannot be checked; received messages are typed loosely.
Received = Any

MISSION_TYPES = frozenset({0, 1, 2})  # MAV_MISSION_TYPE_MISSION, _FENCE, _RALLY
MISSION_TYPE_ALL = 255


def sender(msg: Received) -> tuple[int, int]:
    """(sysid, compid) from the MAVLink header of a received message."""
    return (msg.get_srcSystem(), msg.get_srcComponent())


def addressed_to(msg: Received, system: int | None, component: int | None) -> bool:
    """True if ``msg`` targets this system/component or broadcasts (0); None accepts anything."""
    target_system = getattr(msg, "target_system", 0)
    target_component = getattr(msg, "target_component", 0)
    if system is not None and target_system not in (0, system):
        return False
    return component is None or target_component in (0, component)


def row_to_item_int(row: ItemRow, *, target_system: int, target_component: int) -> Message:
    return mavlink.MAVLink_mission_item_int_message(
        target_system, target_component, row.seq, row.frame, row.command, row.current,
        row.autocontinue, row.param1, row.param2, row.param3, row.param4, row.x, row.y, row.z,
        row.mission_type,
    )


def row_to_item_float(row: ItemRow, *, target_system: int, target_component: int) -> Message:
    """Legacy MISSION_ITEM: x/y in the frame's own units (degrees, metres) as float32."""
    item = row_to_item(row)
    return mavlink.MAVLink_mission_item_message(
        target_system, target_component, row.seq, row.frame, row.command, row.current,
        row.autocontinue, row.param1, row.param2, row.param3, row.param4, item.x, item.y, row.z,
        row.mission_type,
    )


def item_int_to_row(msg: Received) -> ItemRow:
    """The ItemRow a received MISSION_ITEM_INT carries, field for field."""
    return ItemRow(
        seq=int(msg.seq), frame=int(msg.frame), command=int(msg.command),
        current=int(msg.current), autocontinue=int(msg.autocontinue),
        param1=msg.param1, param2=msg.param2, param3=msg.param3, param4=msg.param4,
        x=int(msg.x), y=int(msg.y), z=msg.z, mission_type=int(msg.mission_type),
    )


def count(n: int, mission_type: int, *, target_system: int, target_component: int) -> Message:
    return mavlink.MAVLink_mission_count_message(target_system, target_component, n, mission_type)


def request_int(
    seq: int, mission_type: int, *, target_system: int, target_component: int
) -> Message:
    return mavlink.MAVLink_mission_request_int_message(
        target_system, target_component, seq, mission_type
    )


def request_list(mission_type: int, *, target_system: int, target_component: int) -> Message:
    return mavlink.MAVLink_mission_request_list_message(
        target_system, target_component, mission_type
    )


def clear_all(mission_type: int, *, target_system: int, target_component: int) -> Message:
    return mavlink.MAVLink_mission_clear_all_message(target_system, target_component, mission_type)


def ack(result: int, mission_type: int, *, target_system: int, target_component: int) -> Message:
    """MISSION_ACK; ``result`` is a MAV_MISSION_RESULT value."""
    return mavlink.MAVLink_mission_ack_message(
        target_system, target_component, result, mission_type
    )
