"""Our dialect's messages survive the wire as the values the services use."""

from __future__ import annotations

import math

import pytest

from gcs.link.messages import (
    LEGS_PER_CHUNK,
    ReplanReason,
    ReplanRequest,
    ReplanState,
    leg_budget_msgs,
    request_from_msg,
    request_msg,
    status_msg,
)
from missions.mavlink import uav_replan_dialect as d
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID

REQ = ReplanRequest(
    system_id=4, component_id=AGENT_COMPONENT_ID, request_id=7, time_boot_ms=123456,
    lat_deg=47.3977421,
    lon_deg=8.5455938, alt_amsl_m=518.5, next_seq=6, remaining_distance_m=2100.0,
    remaining_distance_std_m=40.0, remaining_time_s=700.0, remaining_time_std_s=12.5,
    remaining_energy_wh=42.25, remaining_energy_std_wh=1.5, fault_type=2, fault_magnitude=4.0,
    wind_north_m_s=-1.5, wind_east_m_s=2.25, speed_factor=0.75, parasitic_power_w=60.0)


def _wire(msg: d.MAVLink_message, *, system: int, component: int) -> d.MAVLink_message:
    mav = d.MAVLink(None, srcSystem=system, srcComponent=component)
    mav.robust_parsing = False
    return mav.decode(bytearray(msg.pack(mav)))


def test_request_round_trips_through_the_wire() -> None:
    """lat/lon go as degE7 (1 cm), everything else as float32; sender comes from the header."""
    back = request_from_msg(_wire(request_msg(REQ), system=4, component=AGENT_COMPONENT_ID))
    for name in REQ.__dataclass_fields__:
        assert getattr(back, name) == pytest.approx(getattr(REQ, name), rel=1e-6, abs=1e-7), name


def test_status_carries_state_reason_count_crc_and_reward() -> None:
    """REPLAN_STATUS fields as the agent will read them."""
    m = _wire(status_msg(target_system=4, target_component=AGENT_COMPONENT_ID, request_id=7,
                         state=ReplanState.UPLOADED, item_count=18, crc32=0xC29A7BA2,
                         reward=45.0), system=GCS_SYSTEM_ID, component=GCS_COMPONENT_ID)
    assert (m.request_id, m.state, m.item_count, m.mission_crc32, m.reward, m.reason) == (
        7, ReplanState.UPLOADED, 18, 0xC29A7BA2, 45.0, ReplanReason.NONE)


def test_status_reward_is_nan_unless_uploaded() -> None:
    """The dialect says NaN otherwise."""
    m = _wire(status_msg(target_system=4, target_component=AGENT_COMPONENT_ID, request_id=7,
                         state=ReplanState.REFUSED, reason=ReplanReason.BAD_REQUEST),
              system=GCS_SYSTEM_ID, component=GCS_COMPONENT_ID)
    assert math.isnan(m.reward) and m.reason == ReplanReason.BAD_REQUEST


def test_leg_budgets_come_in_chunks_of_twenty() -> None:
    """45 legs: chunks at 0, 20, 40 with counts 20, 20, 5, zero padded; a resend starts later."""
    times = [float(k) for k in range(45)]
    msgs = leg_budget_msgs(target_system=1, target_component=AGENT_COMPONENT_ID, crc32=5,
                           time_s=times,
                           energy_wh=times, margin_frac=0.08)
    assert [(m.leg_index_start, m.count) for m in msgs] == [(0, 20), (20, 20), (40, 5)]
    assert list(msgs[2].time_s) == [40.0, 41.0, 42.0, 43.0, 44.0] + [0.0] * (LEGS_PER_CHUNK - 5)
    assert all(m.total_legs == 45 for m in msgs)
    again = leg_budget_msgs(target_system=1, target_component=AGENT_COMPONENT_ID, crc32=5,
                            time_s=times,
                            energy_wh=times, margin_frac=0.08, start_leg=20)
    assert [m.leg_index_start for m in again] == [20, 40]
