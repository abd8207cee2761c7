"""Request bookkeeping: repeats, stale ids (uint16 wrap), busy vehicles."""

from __future__ import annotations

import dataclasses

from gcs.link.messages import ReceivedRequest
from gcs.services.requests import RequestBook, Status, Verdict
from missions.mavlink.identity import AGENT_COMPONENT_ID
from missions.mavlink.replan import ReplanState

REQ = ReceivedRequest(
    system_id=1, component_id=AGENT_COMPONENT_ID, request_id=10, time_boot_ms=0, lat_deg=0.0,
    lon_deg=0.0,
    alt_amsl_m=0.0, next_seq=0, remaining_distance_m=0.0, remaining_distance_std_m=0.0,
    remaining_flight_time_s=0.0, remaining_flight_time_std_s=0.0, remaining_energy_wh=0.0,
    remaining_energy_std_wh=0.0, fault_type=0, fault_magnitude=0.0, wind_north_m_s=0.0,
    wind_east_m_s=0.0, speed_factor=1.0, parasitic_power_w=0.0)


def _book(request_id: int, state: ReplanState) -> RequestBook:
    book = RequestBook()
    book.set(Status(system_id=1, component_id=AGENT_COMPONENT_ID, request_id=request_id,
                    state=state))
    return book


def test_first_request_is_new() -> None:
    """Nothing booked for the vehicle: plan it."""
    assert RequestBook().classify(REQ)[0] is Verdict.NEW


def test_same_id_is_a_repeat() -> None:
    """The agent resends until it hears a status: answer, do not plan again."""
    assert _book(10, ReplanState.PLANNING).classify(REQ)[0] is Verdict.REPEAT


def test_newer_id_while_planning_is_busy() -> None:
    """One replan per vehicle at a time."""
    req = dataclasses.replace(REQ, request_id=11)
    assert _book(10, ReplanState.PLANNING).classify(req)[0] is Verdict.BUSY


def test_newer_id_after_a_final_status_is_new() -> None:
    """Once the last one ended, the next request is planned."""
    req = dataclasses.replace(REQ, request_id=11)
    assert _book(10, ReplanState.UPLOADED).classify(req)[0] is Verdict.NEW


def test_older_id_is_stale_across_the_uint16_wrap() -> None:
    """65535 is older than 2 (the counter wrapped); 9 is older than 10."""
    assert _book(2, ReplanState.UPLOADED).classify(
        dataclasses.replace(REQ, request_id=65535))[0] is Verdict.STALE
    assert _book(10, ReplanState.UPLOADED).classify(
        dataclasses.replace(REQ, request_id=9))[0] is Verdict.STALE


def test_a_final_status_is_repeated_for_a_while_then_no_more() -> None:
    """A lost UPLOADED is never asked for again (the agent stopped repeating at RECEIVED), so
    the keep-alive sends it again for final_repeat_s after it was booked, then stops."""
    book = RequestBook(final_repeat_s=3.0)
    book.set(Status(system_id=1, component_id=AGENT_COMPONENT_ID, request_id=10,
                    state=ReplanState.UPLOADED),
             now_s=100.0)
    assert [s.request_id for s in book.to_repeat(102.9)] == [10]
    assert book.to_repeat(103.0) == []


def test_a_request_in_progress_is_repeated_until_it_ends() -> None:
    """RECEIVED/PLANNING are kept alive however long planning takes; the next request's
    status replaces the previous final one at once."""
    book = RequestBook(final_repeat_s=3.0)
    book.set(Status(system_id=1, component_id=AGENT_COMPONENT_ID, request_id=10,
                    state=ReplanState.UPLOADED),
             now_s=100.0)
    book.set(Status(system_id=1, component_id=AGENT_COMPONENT_ID, request_id=11,
                    state=ReplanState.PLANNING),
             now_s=100.5)
    assert [s.request_id for s in book.to_repeat(1000.0)] == [11]
