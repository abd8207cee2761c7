"""Our dialect's messages <-> frozen values with units in their names.

The services work with these values; only this module knows field order and wire scaling.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

from missions.mavlink import uav_replan_dialect as d
from missions.mavlink.statustext import OperatorText

Message = d.MAVLink_message
LEGS_PER_CHUNK = 20
MAV_TYPE_GCS = 6
MAV_AUTOPILOT_INVALID = 8
MAV_STATE_ACTIVE = 4


class ReplanState(IntEnum):
    RECEIVED = d.UAV_REPLAN_STATE_RECEIVED
    PLANNING = d.UAV_REPLAN_STATE_PLANNING
    UPLOADED = d.UAV_REPLAN_STATE_UPLOADED
    NO_PLAN = d.UAV_REPLAN_STATE_NO_PLAN
    REFUSED = d.UAV_REPLAN_STATE_REFUSED


class ReplanReason(IntEnum):
    NONE = d.UAV_REPLAN_REASON_NONE
    INFEASIBLE = d.UAV_REPLAN_REASON_INFEASIBLE
    DEADLINE = d.UAV_REPLAN_REASON_DEADLINE
    UPLOAD_FAILED = d.UAV_REPLAN_REASON_UPLOAD_FAILED
    BUSY = d.UAV_REPLAN_REASON_BUSY
    BAD_REQUEST = d.UAV_REPLAN_REASON_BAD_REQUEST
    NO_MISSION = d.UAV_REPLAN_REASON_NO_MISSION
    STALE_REQUEST = d.UAV_REPLAN_REASON_STALE_REQUEST


FAULT_TYPES = frozenset(range(d.UAV_REPLAN_FAULT_TYPE_ENUM_END))


@dataclass(frozen=True, slots=True, kw_only=True)
class ReplanRequest:
    """A REPLAN_REQUEST as received: who sent it, and its fields in SI units."""

    system_id: int
    component_id: int
    request_id: int
    time_boot_ms: int
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    next_seq: int
    remaining_distance_m: float
    remaining_distance_std_m: float
    remaining_time_s: float
    remaining_time_std_s: float
    remaining_energy_wh: float
    remaining_energy_std_wh: float
    fault_type: int
    fault_magnitude: float
    wind_north_m_s: float
    wind_east_m_s: float
    speed_factor: float
    parasitic_power_w: float


def request_from_msg(msg: Any) -> ReplanRequest:
    return ReplanRequest(
        system_id=msg.get_srcSystem(), component_id=msg.get_srcComponent(),
        request_id=int(msg.request_id), time_boot_ms=int(msg.time_boot_ms),
        lat_deg=msg.lat_deg_e7 / 1e7, lon_deg=msg.lon_deg_e7 / 1e7,
        alt_amsl_m=float(msg.alt_amsl_m), next_seq=int(msg.next_seq),
        remaining_distance_m=float(msg.remaining_distance_m),
        remaining_distance_std_m=float(msg.remaining_distance_std_m),
        remaining_time_s=float(msg.remaining_flight_time_s),
        remaining_time_std_s=float(msg.remaining_flight_time_std_s),
        remaining_energy_wh=float(msg.remaining_energy_wh),
        remaining_energy_std_wh=float(msg.remaining_energy_std_wh),
        fault_type=int(msg.fault_type), fault_magnitude=float(msg.fault_magnitude),
        wind_north_m_s=float(msg.wind_north_m_s), wind_east_m_s=float(msg.wind_east_m_s),
        speed_factor=float(msg.speed_factor), parasitic_power_w=float(msg.parasitic_power_w),
    )


def request_msg(req: ReplanRequest, *, target_system: int = 0,
                target_component: int = 0) -> Message:
    """The wire form of a request (the fake agent in tests; an operator's replay tool)."""
    return d.MAVLink_replan_request_message(
        target_system, target_component, req.request_id, req.time_boot_ms,
        round(req.lat_deg * 1e7), round(req.lon_deg * 1e7), req.alt_amsl_m, req.next_seq,
        req.remaining_distance_m, req.remaining_distance_std_m, req.remaining_time_s,
        req.remaining_time_std_s, req.remaining_energy_wh, req.remaining_energy_std_wh,
        req.fault_type, req.fault_magnitude, req.wind_north_m_s, req.wind_east_m_s,
        req.speed_factor, req.parasitic_power_w,
    )


def status_msg(*, target_system: int, target_component: int, request_id: int,
               state: ReplanState, reason: ReplanReason = ReplanReason.NONE,
               item_count: int = 0, crc32: int = 0, reward: float = math.nan) -> Message:
    return d.MAVLink_replan_status_message(
        target_system, target_component, request_id, int(state), item_count, crc32, reward,
        int(reason),
    )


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
