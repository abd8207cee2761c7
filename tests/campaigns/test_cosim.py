"""One co-simulated flight: deterministic, and each policy does what it says."""

from __future__ import annotations

import dataclasses

from campaigns.cosim import fly
from campaigns.draws import draw


def test_same_draw_same_flight() -> None:
    """Flying one draw twice gives equal results (wall timings aside)."""
    d = draw(3)
    assert fly(d, "rtl") == fly(d, "rtl")


def test_rtl_returns_home_on_the_first_trigger() -> None:
    """Draw 1 (a sensed parasitic load at 77 s): rtl holds nothing, it goes home and lands."""
    r = fly(draw(1), "rtl")
    assert r.decisions[0].action == "hold_and_request_replan"
    assert r.safe and r.replans == 0 and r.flight_time_s < 300


def test_none_flies_on_without_decisions() -> None:
    """Without an agent nothing is decided and the whole trajectory is attempted."""
    r = fly(draw(1), "none")
    assert r.decisions == () and r.detected == ""


def test_fault_free_flight_lands_at_base_with_no_trigger() -> None:
    """No fault within the flight: no detection, no decision, home with all 12 originals."""
    d = dataclasses.replace(draw(2), fault_onset_s=9000.0)
    r = fly(d, "rtl")
    assert r.safe and r.decisions == () and r.reward == r.original_reward


def test_replan_resumes_a_verified_mission_and_gets_home() -> None:
    """Draw 1: the agent holds, the plan arrives 3.5 s later, is verified, flown, and home."""
    r = fly(draw(1), "replan")
    kinds = [x.action for x in r.decisions]
    assert kinds[:2] == ["hold_and_request_replan", "resume"]
    assert r.decisions[1].time_s - r.decisions[0].time_s == 3.5
    assert r.safe and r.replans >= 1 and r.reward > fly(draw(1), "rtl").reward
