"""The decision policy: triggers, one replan per fault, limits and the step-4 fallbacks."""

from __future__ import annotations

from dataclasses import replace

from missions.mavlink.replan import ReplanFault, ReplanState, ReplanStatus
from missions.scenario import FaultType
from onboard.policy import (
    ActionKind, DownloadedMission, FaultReport, Health, Phase, PolicyConfig, PolicyState, decide,
)
from onboard.telemetry import Home

HOME = Home(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)
CONFIG = PolicyConfig(margin_frac=0.05, hysteresis_frac=0.03, max_replans=2, plan_timeout_s=30.0,
                      min_replan_interval_s=60.0)
FAULT = FaultReport(type=FaultType.CELL_LOSS, magnitude=1.0, key="cell_loss:series:1:True")


def health(*, battery_s: float = 1500.0, need_s: float = 1000.0, faults: tuple[FaultReport, ...] = (),
           home_s: float = 60.0) -> Health:
    return Health(time_s=0.0, position_enu_m=(1.0, 2.0, 30.0), home=HOME, next_seq=4,
                  battery_time_s=battery_s, battery_time_std_s=5.0, battery_time_low_s=battery_s,
                  battery_energy_wh=battery_s / 20.0, battery_energy_std_wh=0.0,
                  need_time_s=need_s, need_energy_wh=need_s / 20.0, home_time_s=home_s,
                  home_energy_wh=home_s / 20.0, ground_speed_m_s=6.0, faults=faults)


def waiting(now_s: float = 100.0) -> PolicyState:
    d = decide(PolicyState(), now_s=now_s, config=CONFIG, health=health(faults=(FAULT,)))
    return d.state


def test_healthy_flight_continues() -> None:
    """Enough battery for the mission plus margin and no fault: nothing to do."""
    d = decide(PolicyState(), now_s=10.0, config=CONFIG, health=health())
    assert d.action.kind is ActionKind.CONTINUE


def test_fault_triggers_hold_and_request() -> None:
    """A newly isolated fault holds and asks for a plan carrying the fault and the estimates."""
    d = decide(PolicyState(), now_s=100.0, config=CONFIG, health=health(faults=(FAULT,)))
    assert d.action.kind is ActionKind.HOLD_AND_REQUEST_REPLAN
    request = d.action.request
    assert request is not None and request.request_id == 1 and request.time_boot_ms == 100_000
    assert request.fault_type is ReplanFault.CELL_LOSS and request.next_seq == 4
    assert request.remaining_distance_m == 1500.0 * 6.0
    assert d.state.phase is Phase.WAITING


def test_the_request_places_the_hover_point_on_the_globe() -> None:
    """The position about home goes out as latitude, longitude and AMSL altitude (up: the
    height above home)."""
    d = decide(PolicyState(), now_s=100.0, config=CONFIG, health=health(faults=(FAULT,)))
    request = d.action.request
    assert request is not None
    assert (request.lat_deg, request.lon_deg, request.alt_amsl_m) == HOME.to_geodetic(
        (1.0, 2.0, 30.0))
    assert request.alt_amsl_m == HOME.alt_amsl_m + 30.0 and request.lat_deg > HOME.lat_deg


def test_shortfall_triggers_rul_short() -> None:
    """Battery below need plus margin triggers a RUL_SHORT request."""
    d = decide(PolicyState(), now_s=50.0, config=CONFIG, health=health(battery_s=1040.0))
    assert d.action.kind is ActionKind.HOLD_AND_REQUEST_REPLAN
    assert d.action.request is not None
    assert d.action.request.fault_type is ReplanFault.RUL_SHORT


def test_one_replan_per_fault() -> None:
    """After resuming, the same fault (same key) does not trigger again."""
    state = replace(waiting(), phase=Phase.FLYING, last_resume_s=120.0)
    d = decide(state, now_s=400.0, config=CONFIG, health=health(faults=(FAULT,)))
    assert d.action.kind is ActionKind.CONTINUE


def test_shortfall_needs_hysteresis_to_rearm() -> None:
    """A shortfall right after a replan waits until the estimate clears need + margin + hyst."""
    state = replace(waiting(), phase=Phase.FLYING, last_resume_s=0.0, shortfall_armed=False)
    still_short = decide(state, now_s=500.0, config=CONFIG, health=health(battery_s=1040.0))
    assert still_short.action.kind is ActionKind.CONTINUE
    cleared = decide(still_short.state, now_s=510.0, config=CONFIG, health=health(battery_s=1100.0))
    short_again = decide(cleared.state, now_s=520.0, config=CONFIG, health=health(battery_s=1040.0))
    assert short_again.action.kind is ActionKind.HOLD_AND_REQUEST_REPLAN


def test_max_replans_then_rtl() -> None:
    """Beyond max_replans a new fault returns home instead of asking again."""
    state = PolicyState(replans=2, request_id=2)
    d = decide(state, now_s=10.0, config=CONFIG, health=health(faults=(FAULT,)))
    assert d.action.kind is ActionKind.RTL and "no replans left" in d.action.reason


def test_uploaded_and_matching_download_resumes() -> None:
    """UPLOADED -> fetch; a download with that count and CRC32 -> resume at the first item."""
    fetch = decide(waiting(), now_s=105.0, config=CONFIG,
                   status=ReplanStatus(request_id=1, state=ReplanState.UPLOADED, item_count=9,
                                       mission_crc32=0xABCD))
    assert fetch.action.kind is ActionKind.FETCH_MISSION
    resume = decide(fetch.state, now_s=107.0, config=CONFIG,
                    downloaded=DownloadedMission(request_id=1, item_count=9, mission_crc32=0xABCD))
    assert resume.action.kind is ActionKind.RESUME and resume.state.phase is Phase.FLYING


def test_crc_mismatch_rtl() -> None:
    """A downloaded mission whose CRC32 differs from the status is refused: RTL."""
    fetch = decide(waiting(), now_s=105.0, config=CONFIG,
                   status=ReplanStatus(request_id=1, state=ReplanState.UPLOADED, item_count=9,
                                       mission_crc32=0xABCD))
    d = decide(fetch.state, now_s=107.0, config=CONFIG,
               downloaded=DownloadedMission(request_id=1, item_count=9, mission_crc32=0x1234))
    assert d.action.kind is ActionKind.RTL


def test_status_for_another_request_rtl() -> None:
    """A REPLAN_STATUS with another request id is refused and RTL follows."""
    d = decide(waiting(), now_s=105.0, config=CONFIG,
               status=ReplanStatus(request_id=7, state=ReplanState.UPLOADED, item_count=9,
                                   mission_crc32=1))
    assert d.action.kind is ActionKind.RTL and d.state.phase is Phase.RETURNING


def test_a_late_repeat_for_an_earlier_request_is_ignored() -> None:
    """The GCS repeats a final status for 3 s: request 1's UPLOADED arriving while request 2 waits
    neither resumes nor falls back; request 2's own answer still counts."""
    state = replace(waiting(), request_id=2)
    late = decide(state, now_s=105.0, config=CONFIG,
                  status=ReplanStatus(request_id=1, state=ReplanState.UPLOADED, item_count=9,
                                      mission_crc32=1))
    assert late.action.kind is ActionKind.CONTINUE and late.state.phase is Phase.WAITING
    own = decide(late.state, now_s=106.0, config=CONFIG,
                 status=ReplanStatus(request_id=2, state=ReplanState.UPLOADED, item_count=9,
                                     mission_crc32=1))
    assert own.action.kind is ActionKind.FETCH_MISSION


def test_no_plan_and_refused_rtl() -> None:
    """NO_PLAN and REFUSED both end the wait with RTL."""
    for state in (ReplanState.NO_PLAN, ReplanState.REFUSED):
        d = decide(waiting(), now_s=105.0, config=CONFIG,
                   status=ReplanStatus(request_id=1, state=state))
        assert d.action.kind is ActionKind.RTL


def test_timeout_rtl_on_vehicle_time() -> None:
    """No answer within plan_timeout_s of vehicle time: RTL; just before it: keep holding."""
    state = waiting(now_s=100.0)
    assert decide(state, now_s=129.0, config=CONFIG).action.kind is ActionKind.CONTINUE
    assert decide(state, now_s=130.0, config=CONFIG).action.kind is ActionKind.RTL


def test_timeout_waits_for_the_least_wall_time() -> None:
    """The vehicle-time wait is over after 1 s of wall time (a sped-up clock): keep holding
    until min_plan_wait_wall_s of wall time have passed too."""
    state = decide(PolicyState(), now_s=100.0, config=CONFIG, health=health(faults=(FAULT,)),
                   wall_s=1000.0).state
    late = decide(state, now_s=140.0, config=CONFIG, wall_s=1001.0)
    assert late.action.kind is ActionKind.CONTINUE
    over = decide(state, now_s=140.0, config=CONFIG, wall_s=1000.0 + CONFIG.min_plan_wait_wall_s)
    assert over.action.kind is ActionKind.RTL


def test_home_out_of_reach_lands() -> None:
    """A fallback with too little battery to reach home lands where it is."""
    d = decide(waiting(), now_s=200.0, config=CONFIG, health=health(battery_s=50.0, home_s=90.0))
    assert d.action.kind is ActionKind.LAND


def test_holding_stops_before_home_becomes_unreachable() -> None:
    """While waiting, a battery close to the return's need ends the hold with RTL."""
    d = decide(waiting(), now_s=110.0, config=CONFIG, health=health(battery_s=65.0, home_s=60.0))
    assert d.action.kind is ActionKind.RTL


def test_a_mission_short_without_margin_triggers_before_rearming() -> None:
    """Right after a replan, a plan the battery cannot finish even without margin is acted on
    (the hysteresis only covers plans inside the margin band)."""
    state = replace(waiting(), phase=Phase.FLYING, last_resume_s=0.0, shortfall_armed=False)
    d = decide(state, now_s=500.0, config=CONFIG, health=health(battery_s=950.0))
    assert d.action.kind is ActionKind.HOLD_AND_REQUEST_REPLAN
    assert d.action.request is not None
    assert d.action.request.fault_type is ReplanFault.RUL_SHORT


def test_a_mission_past_the_power_deadline_triggers_a_replan() -> None:
    """Energy and time cover the mission, but the pack will not deliver its hungriest leg after
    600 s: the mission (1000 s) is acted on, and the GCS is offered 600 s, not 1500."""
    h = replace(health(), power_deadline_s=600.0)
    d = decide(PolicyState(), now_s=300.0, config=CONFIG, health=h)
    assert d.action.kind is ActionKind.HOLD_AND_REQUEST_REPLAN
    assert d.action.request is not None
    assert d.action.request.remaining_flight_time_s == 600.0


def test_the_power_deadline_does_not_strand_a_vehicle_on_its_way_home() -> None:
    """The deadline is about the mission's legs, not the way home: while waiting for a plan, a
    deadline shorter than the return does not end the hold by landing where the vehicle is."""
    h = replace(health(home_s=90.0), power_deadline_s=30.0)
    d = decide(waiting(), now_s=110.0, config=CONFIG, health=h)
    assert d.action.kind is ActionKind.CONTINUE
