"""The GCS's own dialect messages: requests as received (with their sender), leg budgets."""

from __future__ import annotations

from dataclasses import fields

from gcs.link.messages import LEGS_PER_CHUNK, leg_budget_msgs, received_request
from missions.mavlink import uav_replan_dialect as d
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.replan_codec import request_from_msg, request_msg
from tests.missions.mavlink.test_replan_codec import REQ


def test_a_received_request_is_what_it_says_and_who_sent_it() -> None:
    """The sender comes from the header; every other field is the shared decode's."""
    mav = d.MAVLink(None, srcSystem=4, srcComponent=AGENT_COMPONENT_ID)
    wire = mav.decode(bytearray(request_msg(REQ, target_system=GCS_SYSTEM_ID,
                                            target_component=GCS_COMPONENT_ID).pack(mav)))
    got = received_request(wire)
    assert (got.system_id, got.component_id) == (4, AGENT_COMPONENT_ID)
    plain = request_from_msg(wire)
    assert all(getattr(got, f.name) == getattr(plain, f.name) for f in fields(plain))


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
