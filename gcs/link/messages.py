"""The GCS's messages of our dialect: requests as received, leg budgets, STATUSTEXT, heartbeat.

REPLAN_REQUEST and REPLAN_STATUS themselves are ``missions.mavlink.replan`` values, encoded by
``missions.mavlink.replan_codec`` (shared with the agent); the rest is built here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any

from missions.mavlink import uav_replan_dialect as d
from missions.mavlink.replan import ReplanRequest
from missions.mavlink.replan_codec import request_from_msg
from missions.mavlink.statustext import OperatorText

Message = d.MAVLink_message
LEGS_PER_CHUNK = 20
MAV_TYPE_GCS = 6
MAV_AUTOPILOT_INVALID = 8
MAV_STATE_ACTIVE = 4


@dataclass(frozen=True, slots=True, kw_only=True)
class ReceivedRequest(ReplanRequest):
    """A REPLAN_REQUEST as received: what it says, and who sent it (the agent's system and
    component, where its statuses go)."""

    system_id: int
    component_id: int


def received_request(msg: Any) -> ReceivedRequest:
    req = request_from_msg(msg)
    return ReceivedRequest(system_id=msg.get_srcSystem(), component_id=msg.get_srcComponent(),
                           **{f.name: getattr(req, f.name) for f in fields(req)})


def leg_budget_msgs(*, target_system: int, target_component: int, crc32: int,
                    time_s: Sequence[float], energy_wh: Sequence[float], margin_frac: float,
                    start_leg: int = 0) -> list[Message]:
    """LEG_BUDGETS chunks of 20 legs from ``start_leg`` to the end (leg k ends at item seq k)."""
    if len(time_s) != len(energy_wh):
        raise ValueError(f"{len(time_s)} leg times but {len(energy_wh)} leg energies")
    total = len(time_s)
    out = []
    for first in range(start_leg, total, LEGS_PER_CHUNK):
        n = min(LEGS_PER_CHUNK, total - first)
        pad = [0.0] * (LEGS_PER_CHUNK - n)
        out.append(d.MAVLink_leg_budgets_message(
            target_system, target_component, crc32, total, first, n, margin_frac,
            [*time_s[first:first + n], *pad], [*energy_wh[first:first + n], *pad],
        ))
    return out


def leg_budgets_ack_msg(*, target_system: int, target_component: int, crc32: int,
                        total_legs: int, next_leg_index: int) -> Message:
    return d.MAVLink_leg_budgets_ack_message(target_system, target_component, crc32,
                                             total_legs, next_leg_index)


def statustext_msg(text: OperatorText) -> Message:
    """STATUSTEXT for the operator: no target (every ground station), a standalone message."""
    return d.MAVLink_statustext_message(int(text.severity),
                                        text.text.encode("ascii", errors="replace"))


def gcs_heartbeat_msg() -> Message:
    return d.MAVLink_heartbeat_message(MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0, 0,
                                       MAV_STATE_ACTIVE, 3)
