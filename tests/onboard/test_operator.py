"""The agent's operator messages: a hold and why, a resume with the new plan, RTL and why."""

from __future__ import annotations

import dataclasses

import pytest

from missions.mavlink.replan import ReplanFault, ReplanRequest
from missions.mavlink.statustext import STATUSTEXT_BYTES, Severity
from onboard.operator import operator_messages
from onboard.policy import Action, ActionKind

REQUEST = ReplanRequest(
    request_id=12, time_boot_ms=0, lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=518.0,
    next_seq=4,
    remaining_distance_m=5000.0, remaining_distance_std_m=300.0, remaining_flight_time_s=800.0,
    remaining_flight_time_std_s=50.0, remaining_energy_wh=40.0, remaining_energy_std_wh=3.0,
    fault_type=ReplanFault.CELL_LOSS, fault_magnitude=1.0, wind_north_m_s=0.0,
    wind_east_m_s=0.0, speed_factor=1.0, parasitic_power_w=0.0)


def _hold(**changes: object) -> Action:
    return Action(kind=ActionKind.HOLD_AND_REQUEST_REPLAN, reason="fault cell_loss",
                  request=dataclasses.replace(REQUEST, **changes),  # type: ignore[arg-type]
                  request_id=12)


def test_a_hold_names_the_fault_and_the_request() -> None:
    """HOLD for a fault: a WARNING with the fault in words and the request id."""
    [msg] = operator_messages(_hold())
    assert msg.text == "Hold: fault cell loss, replan 12 requested"
    assert msg.severity is Severity.WARNING


def test_a_hold_for_a_shortfall_says_by_how_much() -> None:
    """HOLD because the battery falls short: the seconds it is short."""
    [msg] = operator_messages(_hold(fault_type=ReplanFault.RUL_SHORT, fault_magnitude=84.6))
    assert msg.text == "Hold: battery 85 s short, replan 12 requested"


def test_a_resume_names_the_new_plan() -> None:
    """RESUME: a NOTICE with the request and its item count."""
    [msg] = operator_messages(Action(kind=ActionKind.RESUME, reason="mission verified",
                                     request_id=12, item_count=14))
    assert msg.text == "Resume: new plan 12, 14 items"
    assert msg.severity is Severity.NOTICE


def test_rtl_says_why() -> None:
    """RTL: a WARNING with the policy's reason."""
    [msg] = operator_messages(Action(kind=ActionKind.RTL, reason="GCS answered NO_PLAN"))
    assert msg.text == "RTL: GCS answered NO PLAN"
    assert msg.severity is Severity.WARNING


def test_a_long_reason_is_split_and_every_piece_fits() -> None:
    """LAND with a long reason: several messages, each at most 50 bytes, the first says LAND."""
    msgs = operator_messages(Action(kind=ActionKind.LAND, reason="downloaded mission does not "
                                    "match the status; home out of reach"))
    assert len(msgs) > 1 and msgs[0].text.startswith("LAND: ")
    assert all(len(m.text.encode("ascii")) <= STATUSTEXT_BYTES for m in msgs)


@pytest.mark.parametrize("kind", [ActionKind.CONTINUE, ActionKind.FETCH_MISSION])
def test_routine_actions_say_nothing(kind: ActionKind) -> None:
    """Continuing and fetching the mission are not the operator's business."""
    assert operator_messages(Action(kind=kind, request_id=3)) == ()
