"""OnboardAgent over an in-memory link: decisions on the vehicle clock, and what they send."""

from __future__ import annotations

import asyncio
import logging
import dataclasses
import math
from collections.abc import AsyncIterator, Awaitable, Callable
from typing import Any

import pytest

from missions.items import Flavour, ItemRow, mission_to_rows, rows_crc32
from missions.loader import load_scenario
from missions.mavlink.replan import ReplanFault, ReplanRequest, ReplanState, ReplanStatus
from missions.mavlink.rtt import transfer_budget_s
from missions.mavlink.statustext import OperatorText, Severity
from missions.performance import PLANNER_ESTIMATE
from missions.plan_items import home_of
from onboard.agent import AgentEvent, OnboardAgent
from onboard.config import AgentConfig
from onboard.estimators.auxiliary import LegBudget
from onboard.link.api import LinkEvent, MissionChanged, VehicleState
from onboard.telemetry import Home
from onboard.link.budgets import MissionBudgets
from onboard.link.connection import LinkError
from onboard.link.modes import Autopilot, Mode
from onboard.policy import ActionKind, Phase, PolicyConfig
from onboard.telemetry import TelemetrySample

pytestmark = pytest.mark.timeout(30)


def _original() -> tuple[tuple[ItemRow, ...], Home]:
    from missions.plan_items import original_mission

    scenario = load_scenario("default")
    home = home_of(scenario.environment)
    rows = tuple(mission_to_rows(original_mission(scenario).mission, Flavour.PX4))
    return rows, Home(lat_deg=home.lat_deg, lon_deg=home.lon_deg, alt_amsl_m=home.alt_amsl_m)


ROWS, HOME = _original()
# Any other mission will do: the agent checks what arrived, it does not plan.
REPLANNED = tuple(dataclasses.replace(r, seq=k) for k, r in enumerate(ROWS[3:]))


class FakeLink:
    """The VehicleLink protocol in memory; the test pushes samples and events."""

    def __init__(self, *, mode: Mode = Mode.MISSION, start_s: float = 100.0) -> None:
        self.home: Home | None = HOME
        self.rows = ROWS
        self.mode = mode
        self.time_s = start_s
        self.seq = 1
        self.position_enu_m = (0.0, 0.0, 30.0)
        self.download_error = False
        self.mode_failures = 0  # the next set_mode calls that fail as on a lossy link
        self.commands: list[tuple[Mode, float]] = []
        self.currents: list[int] = []
        self.requests: list[tuple[ReplanRequest, float]] = []
        self.cancelled = 0
        self.texts: list[OperatorText] = []
        self.sample_q: asyncio.Queue[TelemetrySample] = asyncio.Queue()
        self.event_q: asyncio.Queue[LinkEvent] = asyncio.Queue()

    def state(self) -> VehicleState:
        return VehicleState(autopilot=Autopilot.PX4, mode=self.mode, armed=True,
                            time_s=self.time_s, mission_seq=self.seq,
                            mission_total=len(self.rows))

    async def run(self) -> None:
        await asyncio.Event().wait()

    async def wait_ready(self, timeout_s: float) -> None:
        return None

    async def samples(self) -> AsyncIterator[TelemetrySample]:
        while True:
            yield await self.sample_q.get()

    async def events(self) -> AsyncIterator[LinkEvent]:
        while True:
            yield await self.event_q.get()

    async def download_mission(self) -> tuple[ItemRow, ...]:
        if self.download_error:
            raise LinkError("mission download: timeout")
        return self.rows

    async def set_mode(self, mode: Mode) -> None:
        self.commands.append((mode, asyncio.get_running_loop().time()))
        if self.mode_failures > 0:
            self.mode_failures -= 1
            raise LinkError(f"command 176: no COMMAND_ACK after 3 attempts; the heartbeat still "
                            f"shows {self.mode} after 2 s")
        self.mode = mode

    async def set_current(self, seq: int) -> None:
        self.currents.append(seq)
        self.seq = seq

    def request_replan(self, request: ReplanRequest) -> None:
        self.requests.append((request, asyncio.get_running_loop().time()))

    def cancel_request(self) -> None:
        self.cancelled += 1

    def send_statustext(self, text: OperatorText) -> None:
        self.texts.append(text)

    def push(self, time_s: float, *, shorted: bool = False) -> None:
        self.time_s = time_s
        cells = (0.02 if shorted else 3.9, 3.9, 3.9, 3.9)
        self.sample_q.put_nowait(TelemetrySample(
            time_s=time_s, voltage_v=sum(cells), cell_voltages_v=cells, current_a=15.0,
            position_enu_m=self.position_enu_m, velocity_enu_m_s=(0.0, 0.0, 0.0),
            airspeed_m_s=0.0, mode=str(self.mode), mission_seq=self.seq))


CONFIG = dataclasses.replace(AgentConfig(), policy=PolicyConfig(
    plan_timeout_s=20.0, min_replan_interval_s=1e6))


class Run:
    def __init__(self, link: FakeLink, agent: OnboardAgent, events: list[AgentEvent]) -> None:
        self.link, self.agent, self.events = link, agent, events

    def kinds(self, kind: str) -> list[AgentEvent]:
        return [e for e in self.events if e.kind == kind]

    async def settle(self) -> None:
        for _ in range(50):
            await asyncio.sleep(0.002)

    async def fly(self, start_s: float, end_s: float, *, short_from_s: float = math.inf) -> None:
        t = start_s
        while t <= end_s:
            self.link.push(t, shorted=t >= short_from_s)
            t += 1.0
        await self.settle()

    async def fault_and_hold(self) -> ReplanRequest:
        await self.fly(101.0, 112.0, short_from_s=110.0)
        assert self.link.commands and self.link.commands[-1][0] is Mode.HOLD
        return self.link.requests[-1][0]


def _upload_replanned(r: Run, request: ReplanRequest) -> None:
    """The GCS's UPLOADED for ``request``, with the replanned mission on the vehicle."""
    r.link.rows = REPLANNED
    r.link.event_q.put_nowait(ReplanStatus(
        request_id=request.request_id, state=ReplanState.UPLOADED,
        item_count=len(REPLANNED), mission_crc32=rows_crc32(REPLANNED, Flavour.PX4)))


def _run(body: Callable[[Run], Awaitable[None]], *, link: FakeLink | None = None,
         config: AgentConfig = CONFIG, pace: float = 1.0) -> None:
    """Run the agent on ``link``; its wall clock runs at 1/``pace`` of the vehicle clock."""
    async def main() -> None:
        fake = link or FakeLink()
        events: list[AgentEvent] = []
        agent = OnboardAgent(fake, config, params=PLANNER_ESTIMATE, observer=events.append,
                             wall_clock=lambda: fake.time_s / pace)
        task = asyncio.create_task(agent.run())
        await asyncio.sleep(0.01)
        try:
            await body(Run(fake, agent, events))
        finally:
            task.cancel()
            with pytest.raises(asyncio.CancelledError):
                await task
    asyncio.run(main())


def test_start_downloads_the_vehicle_mission() -> None:
    """The agent's mission is the vehicle's, with model budgets until the GCS sends some."""
    async def body(r: Run) -> None:
        assert r.agent.mission is not None and r.agent.mission.crc32 == rows_crc32(ROWS, Flavour.PX4)
        assert not r.agent.mission.budgets_from_gcs and r.agent.monitor is not None
    _run(body)


def test_every_log_line_names_the_vehicle(caplog: pytest.LogCaptureFixture) -> None:
    """Several agents may share a process (a fleet): each line starts with its sysid."""
    caplog.set_level(logging.INFO, logger="onboard.agent")

    async def body(r: Run) -> None:
        await r.fault_and_hold()
    _run(body)
    lines = [rec.getMessage() for rec in caplog.records if rec.name == "onboard.agent"]
    assert any("event=decision" in line for line in lines)
    assert all(line.startswith(f"sysid={CONFIG.link.system_id} event=") for line in lines)


def test_a_series_cell_loss_holds_and_requests_at_once() -> None:
    """The sample that isolates the fault brings HOLD and REPLAN_REQUEST, well within 1 s."""
    async def body(r: Run) -> None:
        request = await r.fault_and_hold()
        [decision] = [e for e in r.kinds("decision")
                      if e.action is ActionKind.HOLD_AND_REQUEST_REPLAN]
        assert request.fault_type is ReplanFault.CELL_LOSS
        assert request.time_boot_ms == pytest.approx(decision.vehicle_s * 1000, abs=1)
        assert r.link.commands[-1][1] - decision.wall_s < 1.0
        assert r.link.requests[-1][1] - decision.wall_s < 1.0
        assert r.agent.policy.phase is Phase.WAITING
        assert r.kinds("fault")[0].vehicle_s - 110.0 <= 30.0
    _run(body)


def test_a_request_reports_where_the_vehicle_is_on_the_globe() -> None:
    """The hover point goes out as latitude, longitude and AMSL altitude: the latest sample's
    position about home."""
    async def body(r: Run) -> None:
        request = await r.fault_and_hold()
        lat, lon, alt = HOME.to_geodetic(r.link.position_enu_m)
        assert (request.lat_deg, request.lon_deg, request.alt_amsl_m) == (lat, lon, alt)
        assert alt == pytest.approx(HOME.alt_amsl_m + r.link.position_enu_m[2])
    _run(body)


def test_a_hold_tells_the_operator_the_fault() -> None:
    """The hold for a cell loss sends one WARNING STATUSTEXT naming the fault and request."""
    async def body(r: Run) -> None:
        request = await r.fault_and_hold()
        assert r.link.texts == [OperatorText(
            severity=Severity.WARNING,
            text=f"Hold: fault cell loss, replan {request.request_id} requested")]
    _run(body)


def test_a_resume_tells_the_operator_the_new_plan() -> None:
    """After the verified download, a NOTICE names the new plan and its size."""
    async def body(r: Run) -> None:
        request = await r.fault_and_hold()
        _upload_replanned(r, request)
        await r.settle()
        assert r.link.texts[-1] == OperatorText(
            severity=Severity.NOTICE,
            text=f"Resume: new plan {request.request_id}, {len(REPLANNED)} items")
    _run(body)


def test_rtl_tells_the_operator_why() -> None:
    """NO_PLAN from the GCS: the RTL's STATUSTEXT says the GCS had no plan."""
    async def body(r: Run) -> None:
        request = await r.fault_and_hold()
        r.link.event_q.put_nowait(ReplanStatus(request_id=request.request_id,
                                               state=ReplanState.NO_PLAN))
        await r.settle()
        assert r.link.texts[-1] == OperatorText(severity=Severity.WARNING,
                                                text="RTL: GCS answered NO PLAN")
    _run(body)


def test_assessments_follow_vehicle_time_not_wall_time() -> None:
    """60 s of vehicle time delivered in a blink gives six assessments (one per 10 s)."""
    async def body(r: Run) -> None:
        assert r.agent.monitor is not None
        calls: list[float] = []
        original = r.agent.monitor.assess

        def counting(now_s: float) -> Any:
            calls.append(now_s)
            return original(now_s)
        r.agent.monitor.assess = counting  # type: ignore[method-assign]
        await r.fly(101.0, 161.0)
        assert calls == [111.0, 121.0, 131.0, 141.0, 151.0, 161.0]
    _run(body)


def test_a_verified_upload_resumes_the_new_mission() -> None:
    """UPLOADED with the count and CRC32 on the vehicle: download, seq 0, MISSION mode."""
    async def body(r: Run) -> None:
        request = await r.fault_and_hold()
        _upload_replanned(r, request)
        await r.settle()
        assert r.link.currents == [0] and r.link.commands[-1][0] is Mode.MISSION
        assert r.agent.mission is not None and r.agent.mission.count == len(REPLANNED)
        assert r.agent.policy.phase is Phase.FLYING and r.kinds("verified")
    _run(body)


def test_a_mission_mode_command_lost_on_the_link_is_repeated_until_taken(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """At 40 % loss each way a whole round of DO_SET_MODE attempts can go unanswered: the
    verified plan must still be flown, not left hovering in HOLD."""
    monkeypatch.setattr("onboard.agent.MODE_RETRY_PAUSE_S", 0.001)

    async def body(r: Run) -> None:
        request = await r.fault_and_hold()
        r.link.mode_failures = 2
        _upload_replanned(r, request)
        await r.settle()
        assert [m for m, _ in r.link.commands[-3:]] == [Mode.MISSION] * 3
        assert r.link.mode is Mode.MISSION
        assert len([e for e in r.kinds("error") if "mode MISSION" in e.detail]) == 2
        assert r.kinds("mode_set")[-1].detail == str(Mode.MISSION)
    _run(body)


def test_a_mode_command_is_given_up_after_its_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("onboard.agent.MODE_RETRY_PAUSE_S", 0.001)
    monkeypatch.setattr("onboard.agent.MODE_RETRY_WITHIN_S", 0.0)

    async def body(r: Run) -> None:
        request = await r.fault_and_hold()
        r.link.mode_failures = 5
        _upload_replanned(r, request)
        await r.settle()
        assert [m for m, _ in r.link.commands].count(Mode.MISSION) == 1
        assert r.link.mode is Mode.HOLD
    _run(body)


HOVER_ENU_M = (150.0, -60.0, 30.0)


async def _hold_at_hover_point_then_resume(r: Run) -> None:
    r.link.position_enu_m = HOVER_ENU_M
    request = await r.fault_and_hold()
    _upload_replanned(r, request)
    await r.settle()
    assert r.kinds("verified"), "the replanned mission was not resumed"


def test_a_resumed_mission_budgets_its_first_leg_from_the_hover_point() -> None:
    """The model leg budget of the leg resumed on runs from where the vehicle hovered."""
    async def body(r: Run) -> None:
        await _hold_at_hover_point_then_resume(r)
        m = r.agent.mission
        assert m is not None and m.resume_from_enu_m == HOVER_ENU_M
        first = m.items[0]
        leg_m = math.dist(HOVER_ENU_M[:2], first.position_enu_m[:2])
        want_s = leg_m / PLANNER_ESTIMATE.cruise_speed_m_s + first.dwell_s
        assert m.budgets[0].time_s == pytest.approx(want_s, rel=0.02, abs=1.0)
    _run(body)


def test_a_resumed_mission_gates_cruise_on_the_track_from_the_hover_point() -> None:
    """Halfway from the hover point to the first item, flying straight at it, counts as
    cruising on that track (the speed-loss detector's along-track speed is measured on it)."""
    async def body(r: Run) -> None:
        await _hold_at_hover_point_then_resume(r)
        assert r.agent.monitor is not None and r.agent.mission is not None
        target = r.agent.mission.items[0].position_enu_m
        track = (target[0] - HOVER_ENU_M[0], target[1] - HOVER_ENU_M[1])
        norm = math.hypot(*track)
        unit = (track[0] / norm, track[1] / norm)
        halfway = (HOVER_ENU_M[0] + track[0] / 2, HOVER_ENU_M[1] + track[1] / 2, target[2])
        sample = TelemetrySample(
            time_s=200.0, voltage_v=15.6, cell_voltages_v=(3.9,) * 4, current_a=15.0,
            position_enu_m=halfway, velocity_enu_m_s=(6.0 * unit[0], 6.0 * unit[1], 0.0),
            mode="MISSION", mission_seq=0)
        cruising, got = r.agent.monitor.mission.cruise_state(sample, 200.0)
        assert cruising
        assert got == pytest.approx(unit, abs=1e-6)
    _run(body)


def _answer_then_expect_rtl(status: Callable[[int], ReplanStatus]) -> None:
    async def body(r: Run) -> None:
        request = await r.fault_and_hold()
        r.link.rows = REPLANNED
        r.link.event_q.put_nowait(status(request.request_id))
        await r.settle()
        assert r.link.commands[-1][0] is Mode.RTL and r.link.cancelled >= 1
        assert r.agent.policy.phase is Phase.RETURNING
        assert r.agent.mission is not None and r.agent.mission.crc32 == rows_crc32(ROWS, Flavour.PX4)
    _run(body)


def test_a_crc_that_does_not_match_the_vehicle_leads_to_rtl() -> None:
    """The mission read back differs from what the GCS says it uploaded: refused, RTL."""
    _answer_then_expect_rtl(lambda rid: ReplanStatus(
        request_id=rid, state=ReplanState.UPLOADED, item_count=len(REPLANNED),
        mission_crc32=rows_crc32(REPLANNED, Flavour.PX4) ^ 1))


def test_a_status_for_another_request_leads_to_rtl() -> None:
    """An UPLOADED that answers a different request id is not trusted: RTL."""
    _answer_then_expect_rtl(lambda rid: ReplanStatus(
        request_id=rid + 1, state=ReplanState.UPLOADED, item_count=len(REPLANNED),
        mission_crc32=rows_crc32(REPLANNED, Flavour.PX4)))


def test_no_plan_leads_to_rtl() -> None:
    """NO_PLAN from the GCS: RTL."""
    _answer_then_expect_rtl(lambda rid: ReplanStatus(request_id=rid, state=ReplanState.NO_PLAN))


def test_a_failed_download_leads_to_rtl() -> None:
    """UPLOADED but the mission cannot be read back: RTL."""
    async def body(r: Run) -> None:
        request = await r.fault_and_hold()
        r.link.download_error = True
        r.link.event_q.put_nowait(ReplanStatus(
            request_id=request.request_id, state=ReplanState.UPLOADED, item_count=3,
            mission_crc32=1))
        await r.settle()
        assert r.link.commands[-1][0] is Mode.RTL
    _run(body)


def test_the_plan_timeout_runs_on_vehicle_time() -> None:
    """No answer: RTL once 20 s of vehicle time have passed, however little wall time did."""
    async def body(r: Run) -> None:
        await r.fault_and_hold()
        decided = r.kinds("decision")[-1].vehicle_s
        await r.fly(113.0, decided + 15.0)
        assert r.link.commands[-1][0] is Mode.HOLD
        await r.fly(decided + 16.0, decided + 21.0)
        assert r.link.commands[-1][0] is Mode.RTL
        [rtl] = [e for e in r.kinds("decision") if e.action is ActionKind.RTL]
        assert rtl.vehicle_s - decided == pytest.approx(20.0, abs=1.0)
    _run(body)


def test_a_fast_vehicle_clock_still_gives_the_gcs_its_wall_time() -> None:
    """A vehicle clock ten times wall time (a simulator's speed-up): no RTL at the 20 s of
    vehicle time, only once 5 s of wall time (50 s of vehicle time) have passed."""
    async def body(r: Run) -> None:
        await r.fault_and_hold()
        decided = r.kinds("decision")[-1].vehicle_s
        await r.fly(decided + 1.0, decided + 48.0)
        assert r.link.commands[-1][0] is Mode.HOLD
        await r.fly(decided + 49.0, decided + 52.0)
        [rtl] = [e for e in r.kinds("decision") if e.action is ActionKind.RTL]
        assert rtl.vehicle_s - decided == pytest.approx(50.0, abs=1.0)
    _run(body, pace=10.0)


def test_a_restart_during_rtl_keeps_returning() -> None:
    """Restarted while the vehicle flies home: the agent does not hold it again for a fault."""
    async def body(r: Run) -> None:
        assert r.agent.policy.phase is Phase.RETURNING
        await r.fly(101.0, 112.0, short_from_s=105.0)
        assert r.kinds("fault") and not r.link.commands
    _run(body, link=FakeLink(mode=Mode.RTL))


def test_request_ids_keep_rising_across_restarts() -> None:
    """Ids start from the vehicle clock, so a restarted agent never reuses an older id."""
    ids = []
    for start in (100.0, 400.0):
        async def body(r: Run) -> None:
            ids.append((await r.fault_and_hold()).request_id)
        link = FakeLink(start_s=start)
        link.push = _shifted(link, start - 100.0)  # type: ignore[method-assign]
        _run(body, link=link)
    assert ids[1] > ids[0]


def _shifted(link: FakeLink, by_s: float) -> Callable[..., None]:
    push = FakeLink.push

    def shifted(time_s: float, *, shorted: bool = False) -> None:
        push(link, time_s + by_s, shorted=shorted)
    return shifted


def test_leg_budgets_for_the_mission_on_board_replace_the_model() -> None:
    """LEG_BUDGETS with the mission's CRC32 become its budgets."""
    async def body(r: Run) -> None:
        legs = tuple(LegBudget(time_s=10.0, energy_wh=0.5) for _ in ROWS)
        r.link.event_q.put_nowait(MissionBudgets(mission_crc32=rows_crc32(ROWS, Flavour.PX4),
                                                 legs=legs, margin_frac=0.08))
        await r.settle()
        assert r.agent.mission is not None and r.agent.mission.budgets_from_gcs
        assert r.agent.mission.budgets == legs
    _run(body)


def test_a_mission_replaced_before_departure_is_reloaded() -> None:
    """When the vehicle reports another item count (gcs upload), the agent downloads again."""
    async def body(r: Run) -> None:
        r.link.rows = REPLANNED
        r.link.event_q.put_nowait(MissionChanged(count=len(REPLANNED)))
        await r.settle()
        assert r.agent.mission is not None and r.agent.mission.count == len(REPLANNED)
    _run(body)


class SlowGcsLink(FakeLink):
    """A link that has measured a 0.5 s round trip to the GCS."""

    def state(self) -> VehicleState:
        return dataclasses.replace(super().state(), gcs_round_trip_s=0.5)


def test_the_plan_wait_grows_with_the_measured_round_trip_to_the_gcs() -> None:
    """A 0.5 s round trip: RTL only after 20 s plus the transfer budget of the mission on board
    (2 x (2 items + 4) x 0.5 s), not at 20 s."""
    extra_s = transfer_budget_s(len(ROWS), 0.5)

    async def body(r: Run) -> None:
        await r.fault_and_hold()
        decided = r.kinds("decision")[-1].vehicle_s
        await r.fly(113.0, decided + 20.0 + extra_s - 2.0)
        assert r.link.commands[-1][0] is Mode.HOLD
        await r.fly(decided + 20.0 + extra_s - 1.0, decided + 20.0 + extra_s + 2.0)
        [rtl] = [e for e in r.kinds("decision") if e.action is ActionKind.RTL]
        assert rtl.vehicle_s - decided == pytest.approx(20.0 + extra_s, abs=1.0)
    _run(body, link=SlowGcsLink())


def test_the_plan_wait_grows_with_the_plan_the_gcs_says_it_is_uploading() -> None:
    """At a 0.5 s round trip, a PLANNING status announcing a plan three times as long as the
    mission on board: RTL after 20 s plus that plan's transfer budget, not the mission's."""
    longer = 3 * len(ROWS)
    extra_s = transfer_budget_s(longer, 0.5)
    assert extra_s > transfer_budget_s(len(ROWS), 0.5) + 10.0

    async def body(r: Run) -> None:
        request = await r.fault_and_hold()
        decided = r.kinds("decision")[-1].vehicle_s
        r.link.event_q.put_nowait(ReplanStatus(request_id=request.request_id,
                                               state=ReplanState.PLANNING, item_count=longer,
                                               mission_crc32=0, reason=0))
        await r.fly(113.0, decided + 20.0 + extra_s - 2.0)
        assert r.link.commands[-1][0] is Mode.HOLD
        await r.fly(decided + 20.0 + extra_s - 1.0, decided + 20.0 + extra_s + 2.0)
        [rtl] = [e for e in r.kinds("decision") if e.action is ActionKind.RTL]
        assert rtl.vehicle_s - decided == pytest.approx(20.0 + extra_s, abs=1.0)
    _run(body, link=SlowGcsLink())
