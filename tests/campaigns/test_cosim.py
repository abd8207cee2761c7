"""One co-simulated flight: deterministic, and each policy does what it says."""

from __future__ import annotations

import dataclasses
import math

import pytest

from campaigns import cosim

from campaigns.cosim import CosimSettings, _Flight, fly, fly_all, hold_point_enu_m
from campaigns.draws import draw
from campaigns.policies import CampaignPolicy
from mavlink_sim import FlightMode
from onboard.policy import ActionKind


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


def test_a_pack_near_its_power_cliff_is_flown_home_in_time() -> None:
    """Draw 691 (series cell loss, 63-flight pack, 3.4 N): at half charge the three groups left
    could not hold the last upwind leg's power, and the replanned vehicle cut off 27 m from base
    while its energy estimate still read 27 Wh. The power deadline caps the time the GCS is
    offered, so the plan is one the pack can still deliver."""
    r = fly(draw(691), "replan")
    assert r.detected == "cell_loss" and r.replans >= 1
    assert r.safe


@pytest.mark.slow  # over 10 s: make test-all runs it
def test_fly_all_equals_flying_each_alone() -> None:
    """Flights sharing their stretch before the first action (rtl, replan at two margins)
    give exactly what each gives flown alone."""
    d, s = draw(2), CosimSettings()
    tight = dataclasses.replace(s, planner=dataclasses.replace(
        s.planner, gcs_margin_frac=0.0, floor_at_agent_margin=False))
    runs = [("replan", s), ("rtl", s), ("replan", tight), ("none", s)]
    assert fly_all(d, runs) == [fly(d, p, x) for p, x in runs]


def test_a_new_detection_is_decided_on_at_once() -> None:
    """Draw 2: the parasitic load is isolated at 139 s, between the 135 s and 145 s
    assessments; as onboard, the agent acts on it then, not at the next cadence."""
    f = _Flight(draw(2), CampaignPolicy.RTL, CosimSettings())
    f.start()
    action = f.advance(until_action=True)
    assert action is not None and action.kind is ActionKind.HOLD_AND_REQUEST_REPLAN
    assert f.agent is not None and f.vehicle.time_s == f.agent.detections[0].detected_s == 139.0


def test_hold_point_is_the_braking_stop_ahead() -> None:
    """A vehicle put in HOLD at cruise hovers where it stops, metres ahead of where it was."""
    f = _Flight(draw(2), CampaignPolicy.NONE, CosimSettings())
    f.start()
    v = f.vehicle
    while v.flight_time_s < 60.0 or math.hypot(*v.kin.velocity_enu_m_s[:2]) < 5.0:
        v.step(0.5)
    before = v.position_enu_m
    v.set_mode(FlightMode.HOLD)
    hover = hold_point_enu_m(v)
    assert math.dist(before[:2], hover[:2]) > 3.0
    for _ in range(40):
        v.step(0.5)
    assert math.dist(v.position_enu_m[:2], hover[:2]) < 0.5


def test_replan_plans_from_where_the_vehicle_hovers(monkeypatch: pytest.MonkeyPatch) -> None:
    """Draw 126 decides at 6 m/s: the plan is costed from the point where HOLD has stopped the
    vehicle when the plan arrives, not from the decision point metres short of it (such plans
    led into obstacle B09 in 5 of 1,000 flights)."""
    starts: list[tuple[float, ...]] = []
    hovering: list[tuple[float, ...]] = []
    real_replan, real_deliver = cosim.replan, cosim._Flight._deliver

    def replan(*args: object, **kwargs: object) -> object:
        starts.append(kwargs["position_enu_m"])  # type: ignore[arg-type]
        return real_replan(*args, **kwargs)  # type: ignore[arg-type]

    def deliver(self: cosim._Flight, pending: object) -> None:
        hovering.append(self.vehicle.position_enu_m)
        real_deliver(self, pending)  # type: ignore[arg-type]

    monkeypatch.setattr(cosim, "replan", replan)
    monkeypatch.setattr(cosim._Flight, "_deliver", deliver)
    fly(draw(126), "replan")
    assert starts and len(starts) == len(hovering)
    assert all(math.dist(a[:2], b[:2]) < 0.1 for a, b in zip(starts, hovering, strict=True))
