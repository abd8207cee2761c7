"""mavlink_for: our dialect on real pymavlink UDP connections over 127.0.0.1."""

from __future__ import annotations

import math
import os
import socket
from collections.abc import Iterator
from typing import Any

os.environ["MAVLINK20"] = "1"

import pytest
from pymavlink import mavutil

from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.dialect import mavlink_for
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def pair() -> Iterator[tuple[mavutil.mavfile, mavutil.mavfile]]:
    port = _free_udp_port()
    gcs = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{port}", source_system=GCS_SYSTEM_ID, source_component=GCS_COMPONENT_ID
    )
    agent = mavutil.mavlink_connection(
        f"udpout:127.0.0.1:{port}", source_system=1, source_component=AGENT_COMPONENT_ID
    )
    try:
        yield gcs, agent
    finally:
        agent.close()
        gcs.close()


def _request(mav: mavlink.MAVLink) -> mavlink.MAVLink_replan_request_message:
    return mavlink.MAVLink_replan_request_message(
        target_system=255,
        target_component=GCS_COMPONENT_ID,
        request_id=7,
        time_boot_ms=207_500,
        lat_deg_e7=473_977_420,
        lon_deg_e7=85_455_940,
        alt_amsl_m=518.25,
        next_seq=4,
        remaining_distance_m=2150.5,
        remaining_distance_std_m=120.0,
        remaining_flight_time_s=301.0,
        remaining_flight_time_std_s=15.5,
        remaining_energy_wh=41.75,
        remaining_energy_std_wh=2.5,
        fault_type=mavlink.UAV_REPLAN_FAULT_CELL_LOSS,
        fault_magnitude=1.0,
        wind_north_m_s=-2.5,
        wind_east_m_s=1.25,
        speed_factor=0.875,
        parasitic_power_w=math.nan,
    )


def test_replan_request_round_trip_over_udp(pair: tuple[mavutil.mavfile, mavutil.mavfile]) -> None:
    """A REPLAN_REQUEST sent by the agent decodes at the GCS field for field, header included."""
    gcs, agent = pair
    mavlink_for(gcs, source_system=GCS_SYSTEM_ID, source_component=GCS_COMPONENT_ID)
    agent_mav = mavlink_for(agent, source_system=1, source_component=AGENT_COMPONENT_ID)
    sent = _request(agent_mav)
    agent_mav.send(sent)
    got = gcs.recv_match(type="REPLAN_REQUEST", blocking=True, timeout=3)
    assert got is not None
    assert (got.get_srcSystem(), got.get_srcComponent()) == (1, AGENT_COMPONENT_ID)
    for name in sent.get_fieldnames():
        want, have = getattr(sent, name), getattr(got, name)
        if isinstance(want, float) and math.isnan(want):
            assert math.isnan(have), name
        else:
            assert have == pytest.approx(want, rel=1e-7), name


def test_common_messages_still_decode(pair: tuple[mavutil.mavfile, mavutil.mavfile]) -> None:
    """The dialect includes common.xml: a HEARTBEAT still goes through."""
    gcs, agent = pair
    mavlink_for(gcs, source_system=GCS_SYSTEM_ID, source_component=GCS_COMPONENT_ID)
    agent_mav = mavlink_for(agent, source_system=1, source_component=AGENT_COMPONENT_ID)
    agent_mav.heartbeat_send(
        mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0
    )
    got = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=3)
    assert got is not None and got.type == mavlink.MAV_TYPE_ONBOARD_CONTROLLER


def test_signing_survives_the_swap(pair: tuple[mavutil.mavfile, mavutil.mavfile]) -> None:
    """Signing set up before mavlink_for stays on: the agent signs, a GCS that demands
    signatures accepts its message and rejects an unsigned one."""
    gcs, agent = pair
    key = bytes(range(32))
    agent.setup_signing(key, sign_outgoing=True, link_id=3)
    gcs.setup_signing(key, sign_outgoing=False, allow_unsigned_callback=lambda mav, msg_id: False)
    gcs_mav = mavlink_for(gcs, source_system=GCS_SYSTEM_ID, source_component=GCS_COMPONENT_ID)
    agent_mav = mavlink_for(agent, source_system=1, source_component=AGENT_COMPONENT_ID)
    assert agent_mav.signing.secret_key == key and agent_mav.signing.sign_outgoing
    assert gcs_mav.signing.allow_unsigned_callback is not None
    agent_mav.send(_request(agent_mav))
    got = gcs.recv_match(type="REPLAN_REQUEST", blocking=True, timeout=3)
    assert got is not None and got.get_signed()
    agent_mav.signing.sign_outgoing = False
    agent_mav.send(_request(agent_mav))
    assert gcs.recv_match(type="REPLAN_REQUEST", blocking=True, timeout=0.5) is None


def test_leg_budgets_fill_one_message_of_twenty_legs() -> None:
    """LEG_BUDGETS carries 20 legs per chunk and packs within the MAVLink 2 payload limit."""
    mav = mavlink.MAVLink(None, srcSystem=GCS_SYSTEM_ID, srcComponent=GCS_COMPONENT_ID)
    msg = mavlink.MAVLink_leg_budgets_message(
        target_system=1,
        target_component=AGENT_COMPONENT_ID,
        mission_crc32=0xDEADBEEF,
        total_legs=45,
        leg_index_start=40,
        count=5,
        margin=0.2,
        time_s=[10.0 * i for i in range(20)],
        energy_wh=[0.5 * i for i in range(20)],
    )
    got: Any = mav.decode(bytearray(msg.pack(mav)))
    assert got.mission_crc32 == 0xDEADBEEF and list(got.time_s) == [10.0 * i for i in range(20)]
    assert len(msg.get_payload() or b"") <= 255
