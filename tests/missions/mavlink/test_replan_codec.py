"""REPLAN_REQUEST and REPLAN_STATUS survive the wire as the values both sides use."""

from __future__ import annotations

import math
from dataclasses import fields, replace

import pytest

from missions.mavlink import uav_replan_dialect as d
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.replan import (
    ReplanFault,
    ReplanReason,
    ReplanRequest,
    ReplanState,
    ReplanStatus,
)
from missions.mavlink.replan_codec import request_from_msg, request_msg, status_from_msg, status_msg

REQ = ReplanRequest(
    request_id=7, time_boot_ms=123456, lat_deg=47.3977421, lon_deg=8.5455938, alt_amsl_m=518.5,
    next_seq=6, remaining_distance_m=2100.0, remaining_distance_std_m=40.0,
    remaining_flight_time_s=700.0, remaining_flight_time_std_s=12.5, remaining_energy_wh=42.25,
    remaining_energy_std_wh=1.5, fault_type=ReplanFault.PARASITIC_LOAD, fault_magnitude=4.0,
    wind_north_m_s=-1.5, wind_east_m_s=2.25, speed_factor=0.75, parasitic_power_w=60.0)


def _wire(msg: d.MAVLink_message, *, system: int, component: int) -> d.MAVLink_message:
    mav = d.MAVLink(None, srcSystem=system, srcComponent=component)
    mav.robust_parsing = False
    return mav.decode(bytearray(msg.pack(mav)))


def _to_gcs(req: ReplanRequest) -> d.MAVLink_message:
    return _wire(request_msg(req, target_system=GCS_SYSTEM_ID, target_component=GCS_COMPONENT_ID),
                 system=4, component=AGENT_COMPONENT_ID)


def test_request_round_trips_through_the_wire() -> None:
    """lat/lon go as degE7 (1 cm), everything else as float32."""
    back = request_from_msg(_to_gcs(REQ))
    for f in fields(REQ):
        assert getattr(back, f.name) == pytest.approx(getattr(REQ, f.name), rel=1e-6,
                                                      abs=1e-7), f.name


def test_request_goes_to_the_target_it_is_given() -> None:
    m = _to_gcs(REQ)
    assert (m.target_system, m.target_component) == (GCS_SYSTEM_ID, GCS_COMPONENT_ID)


def test_request_id_and_boot_time_wrap_to_their_field_widths() -> None:
    """uint16 and uint32 on the wire: the agent's counters wrap rather than fail to pack."""
    m = _to_gcs(replace(REQ, request_id=0x1_0005, time_boot_ms=0x1_0000_0010))
    assert (m.request_id, m.time_boot_ms) == (5, 0x10)


def test_a_request_before_any_item_reports_item_zero() -> None:
    assert _to_gcs(replace(REQ, next_seq=-1)).next_seq == 0


def test_status_round_trips_through_the_wire() -> None:
    sent = ReplanStatus(request_id=7, state=ReplanState.UPLOADED, item_count=18,
                        mission_crc32=0xC29A7BA2, reward=45.0)
    m = _wire(status_msg(sent, target_system=4, target_component=AGENT_COMPONENT_ID),
              system=GCS_SYSTEM_ID, component=GCS_COMPONENT_ID)
    assert (m.target_system, m.target_component) == (4, AGENT_COMPONENT_ID)
    assert status_from_msg(m) == sent


def test_status_reward_is_nan_unless_given() -> None:
    """The dialect says NaN for a status that carries no plan."""
    m = _wire(status_msg(ReplanStatus(request_id=7, state=ReplanState.REFUSED,
                                      reason=ReplanReason.BAD_REQUEST),
                         target_system=4, target_component=AGENT_COMPONENT_ID),
              system=GCS_SYSTEM_ID, component=GCS_COMPONENT_ID)
    back = status_from_msg(m)
    assert math.isnan(back.reward) and back.reason == ReplanReason.BAD_REQUEST


def test_a_status_with_an_unknown_state_is_a_value_error_naming_it() -> None:
    m = d.MAVLink_replan_status_message(4, AGENT_COMPONENT_ID, 7, 9, 0, 0, math.nan, 0)
    with pytest.raises(ValueError, match="state 9"):
        status_from_msg(m)
