"""REPLAN_REQUEST and REPLAN_STATUS <-> the values of ``missions.mavlink.replan``.

The one place that knows these messages' field order and wire scaling (1e-7 degrees, uint16
request ids, uint32 boot time), for the agent that sends requests and reads statuses and the GCS
that does the reverse.
"""

from __future__ import annotations

from typing import Any

from missions.mavlink import uav_replan_dialect as d
from missions.mavlink.replan import ReplanRequest, ReplanState, ReplanStatus

Message = d.MAVLink_message


def request_msg(req: ReplanRequest, *, target_system: int, target_component: int) -> Message:
    """The wire form of a request: the id and boot time wrapped to their field widths, a
    negative ``next_seq`` (no item yet) sent as 0."""
    return d.MAVLink_replan_request_message(
        target_system, target_component, req.request_id & 0xFFFF, req.time_boot_ms & 0xFFFFFFFF,
        round(req.lat_deg * 1e7), round(req.lon_deg * 1e7), req.alt_amsl_m, max(req.next_seq, 0),
        req.remaining_distance_m, req.remaining_distance_std_m, req.remaining_flight_time_s,
        req.remaining_flight_time_std_s, req.remaining_energy_wh, req.remaining_energy_std_wh,
        int(req.fault_type), req.fault_magnitude, req.wind_north_m_s, req.wind_east_m_s,
        req.speed_factor, req.parasitic_power_w,
    )


def request_from_msg(msg: Any) -> ReplanRequest:
    """The request a received REPLAN_REQUEST carries (its sender is the caller's to read)."""
    return ReplanRequest(
        request_id=int(msg.request_id), time_boot_ms=int(msg.time_boot_ms),
        lat_deg=msg.lat_deg_e7 / 1e7, lon_deg=msg.lon_deg_e7 / 1e7,
        alt_amsl_m=float(msg.alt_amsl_m), next_seq=int(msg.next_seq),
        remaining_distance_m=float(msg.remaining_distance_m),
        remaining_distance_std_m=float(msg.remaining_distance_std_m),
        remaining_flight_time_s=float(msg.remaining_flight_time_s),
        remaining_flight_time_std_s=float(msg.remaining_flight_time_std_s),
        remaining_energy_wh=float(msg.remaining_energy_wh),
        remaining_energy_std_wh=float(msg.remaining_energy_std_wh),
        fault_type=int(msg.fault_type), fault_magnitude=float(msg.fault_magnitude),
        wind_north_m_s=float(msg.wind_north_m_s), wind_east_m_s=float(msg.wind_east_m_s),
        speed_factor=float(msg.speed_factor), parasitic_power_w=float(msg.parasitic_power_w),
    )


def status_msg(status: ReplanStatus, *, target_system: int, target_component: int) -> Message:
    return d.MAVLink_replan_status_message(
        target_system, target_component, status.request_id, int(status.state),
        status.item_count, status.mission_crc32, status.reward, int(status.reason),
    )


def status_from_msg(msg: Any) -> ReplanStatus:
    """The status a received REPLAN_STATUS carries; ValueError naming a state that is not a
    UAV_REPLAN_STATE."""
    try:
        state = ReplanState(int(msg.state))
    except ValueError:
        raise ValueError(f"REPLAN_STATUS state {int(msg.state)} is not a UAV_REPLAN_STATE") \
            from None
    return ReplanStatus(request_id=int(msg.request_id), state=state,
                        item_count=int(msg.item_count), mission_crc32=int(msg.mission_crc32),
                        reward=float(msg.reward), reason=int(msg.reason))
