"""The daemon's operator messages: what each decision says, in STATUSTEXT-sized pieces."""

from __future__ import annotations

import math

import pytest

from gcs.services.operator import (
    Decision, NoPlan, Received, Refused, Uploaded, operator_messages,
)
from missions.mavlink.replan import ReplanReason
from missions.mavlink.statustext import STATUSTEXT_BYTES, Severity


def _texts(decision: Decision) -> list[str]:
    return [m.text for m in operator_messages(decision)]


def test_a_request_is_announced_with_its_fault() -> None:
    """RECEIVED names the request and the fault, as a NOTICE."""
    [msg] = operator_messages(Received(request_id=12, fault_type=1, fault_magnitude=1.0))
    assert msg.text == "GCS: replan 12 received, fault cell loss"
    assert msg.severity is Severity.NOTICE


def test_a_shortfall_request_says_by_how_much() -> None:
    """A RUL_SHORT request names the seconds the battery is short."""
    assert _texts(Received(request_id=3, fault_type=4, fault_magnitude=84.6)) == [
        "GCS: replan 3 received, battery 85 s short"]


def test_an_upload_compares_rewards_and_gives_the_time_left() -> None:
    """The new plan's reward against the original's, and the flight time left at landing."""
    [msg] = operator_messages(Uploaded(request_id=12, reward=51.0, original_reward=60.0,
                                       time_left_s=296.4, item_count=14))
    assert msg.text == "GCS plan 12: reward 51 (orig 60), 296 s left"
    assert msg.severity is Severity.NOTICE


def test_an_upload_without_a_time_estimate_gives_its_size() -> None:
    """No time left known: the item count instead."""
    assert _texts(Uploaded(request_id=2, reward=40.0, original_reward=math.nan,
                           time_left_s=math.nan, item_count=14)) == [
        "GCS plan 2: reward 40, 14 items"]


def test_no_plan_is_a_warning_with_the_reason_then_the_detail() -> None:
    """NO_PLAN: the reason first, the detail after it."""
    msgs = operator_messages(NoPlan(request_id=7, reason=ReplanReason.INFEASIBLE,
                                    detail="no feasible plan; fallback rtl"))
    assert [m.text for m in msgs] == ["GCS: replan 7 no plan: infeasible",
                                      "GCS: no feasible plan; fallback rtl"]
    assert {m.severity for m in msgs} == {Severity.WARNING}


def test_a_refusal_says_why() -> None:
    """REFUSED names the reason in words."""
    assert _texts(Refused(request_id=9, reason=ReplanReason.NO_MISSION))[0] == (
        "GCS: replan 9 refused: no mission")


@pytest.mark.parametrize("decision", [
    Received(request_id=65535, fault_type=2, fault_magnitude=3.0),
    Uploaded(request_id=65535, reward=12345.0, original_reward=12345.0, time_left_s=99999.0,
             item_count=999),
    Refused(request_id=65535, reason=ReplanReason.STALE_REQUEST,
            detail="hover point (123456 E, 654321 N) m is more than 200 m outside environment "
                   "default"),
], ids=["received", "uploaded", "refused"])
def test_every_message_fits_one_statustext(decision: Decision) -> None:
    """The largest ids and numbers still give messages of at most 50 bytes."""
    texts = _texts(decision)
    assert texts and all(len(t.encode("ascii")) <= STATUSTEXT_BYTES for t in texts)
