"""Request bookkeeping: repeats, stale ids (uint16 wrap), busy vehicles."""

from __future__ import annotations

import dataclasses

from gcs.link.messages import ReplanRequest, ReplanState
from gcs.services.requests import RequestBook, Status, Verdict

REQ = ReplanRequest(
    system_id=1, component_id=191, request_id=10, time_boot_ms=0, lat_deg=0.0, lon_deg=0.0,
    alt_amsl_m=0.0, next_seq=0, remaining_distance_m=0.0, remaining_distance_std_m=0.0,
    remaining_time_s=0.0, remaining_time_std_s=0.0, remaining_energy_wh=0.0,
    remaining_energy_std_wh=0.0, fault_type=0, fault_magnitude=0.0, wind_north_m_s=0.0,
    wind_east_m_s=0.0, speed_factor=1.0, parasitic_power_w=0.0)


def _book(request_id: int, state: ReplanState) -> RequestBook:
    book = RequestBook()
    book.set(Status(system_id=1, component_id=191, request_id=request_id, state=state))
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
