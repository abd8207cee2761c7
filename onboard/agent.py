"""OnboardAgent.run(): one TaskGroup of ingest, estimate (and detect), act, over a VehicleLink.

- ingest: telemetry samples off the link, in vehicle-time order;
- estimate: the health monitor per sample (estimators and fault isolation); an assessment every
  ``period_s`` of *vehicle* time, and at once when a fault is isolated;
- listen: REPLAN_STATUS, LEG_BUDGETS and mission changes off the link;
- act: the policy on each of those, with the vehicle clock as ``now_s`` (so the wait-for-plan
  timeout is vehicle time, never less than ``min_plan_wait_wall_s`` of wall time), and whatever it decides carried out on the link; a hold, a resume,
  an RTL or a LAND is also told to the operator in STATUSTEXT (``onboard/operator.py``).

On start it downloads the vehicle's mission and rebuilds from it and from telemetry (a restart
mid-flight keeps flying the mission the vehicle holds; RTL or LAND in progress is kept).
"""

from __future__ import annotations

import asyncio
import dataclasses
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from missions.mavlink.replan import ReplanState, ReplanStatus
from missions.mavlink.rtt import transfer_budget_s
from missions.performance import PerformanceParams
from onboard.config import AgentConfig
from onboard.estimators.auxiliary import AuxiliaryEstimator
from onboard.estimators.battery import BatteryFilterParams
from onboard.estimators.cell_model import NEW_CELL, CellModel
from onboard.link.api import LinkEvent, MissionChanged, VehicleLink
from onboard.link.budgets import MissionBudgets
from onboard.link.connection import LinkError
from onboard.link.mission import VehicleMission, vehicle_mission
from onboard.link.modes import Autopilot, Mode
from onboard.monitor import HealthMonitor
from onboard.operator import operator_messages
from onboard.policy import (
    Action, ActionKind, Decision, DownloadedMission, Health, Phase, PolicyConfig, PolicyState,
    decide,
)
from onboard.telemetry import TelemetrySample

log = logging.getLogger(__name__)


class _SysidLog(logging.LoggerAdapter):  # type: ignore[type-arg]
    """Every line names its vehicle: several agents may share one process (a fleet)."""

    def process(self, msg: str, kwargs: Any) -> tuple[str, Any]:
        return f"sysid={self.extra['sysid']} {msg}", kwargs  # type: ignore[index]

READY_TIMEOUT_S = 15.0
# A mode command is repeated (each try is the link's own attempts and heartbeat check) for this
# long before the agent gives up on it; between tries it pauses briefly.
MODE_RETRY_WITHIN_S = 30.0
MODE_RETRY_PAUSE_S = 0.5
_MODE_OF = {ActionKind.RTL: Mode.RTL, ActionKind.LAND: Mode.LAND}


@dataclass(frozen=True, slots=True, kw_only=True)
class AgentEvent:
    """What the agent did or saw, stamped with both clocks (observers: console, tests)."""

    kind: str  # ready mission fault decision hold_sent request_sent mode_set status verified error
    wall_s: float
    vehicle_s: float
    detail: str = ""
    action: ActionKind | None = None
    request_id: int = 0


@dataclass(frozen=True, slots=True, kw_only=True)
class Tick:
    time_s: float


@dataclass(frozen=True, slots=True, kw_only=True)
class AgentView:
    """A snapshot for the status view."""

    vehicle_s: float
    mode: str
    phase: Phase
    mission_items: int
    mission_crc32: int
    budgets_from_gcs: bool
    mission_seq: int
    health: Health | None
    faults: tuple[str, ...]
    last_decision: str
    request_id: int
    replans: int
    sample: TelemetrySample | None


Observer = Callable[[AgentEvent], None]


def _ignore(_: AgentEvent) -> None:
    return None


class OnboardAgent:
    def __init__(self, link: VehicleLink, config: AgentConfig, *, params: PerformanceParams,
                 cell: CellModel | None = None, observer: Observer = _ignore,
                 ready_timeout_s: float = READY_TIMEOUT_S,
                 wall_clock: Callable[[], float] = time.monotonic) -> None:
        self.link = link
        self.config = config
        self._log = _SysidLog(log, {"sysid": config.link.system_id})
        self.params = params
        b = config.battery
        self.cell = cell or dataclasses.replace(NEW_CELL, capacity_ah=b.cell_capacity_ah,
                                                cutoff_v=b.cell_cutoff_v)
        self._filter = BatteryFilterParams(voltage_noise_v=b.voltage_noise_v,
                                           current_noise_a=b.current_noise_a)
        self._observer = observer
        self._ready_timeout_s = ready_timeout_s
        self._wall_clock = wall_clock
        self._rng = np.random.default_rng(config.seed)
        self.monitor: HealthMonitor | None = None
        self.mission: VehicleMission | None = None
        self.policy = PolicyState()
        self._budgets: MissionBudgets | None = None
        self._samples: asyncio.Queue[TelemetrySample] = asyncio.Queue()
        self._inbox: asyncio.Queue[Health | LinkEvent | Tick] = asyncio.Queue()
        self._health: Health | None = None
        self._sample: TelemetrySample | None = None
        self._last_decision = ""
        self._fetched: VehicleMission | None = None
        self._planned_items = 0  # the item count the GCS announced for the awaited plan
        self._said_unsensed = False

    # --- the service -------------------------------------------------------------------------
    async def run(self) -> None:
        async with asyncio.TaskGroup() as tg:
            tg.create_task(self.link.run(), name="link")
            await self.link.wait_ready(self._ready_timeout_s)
            await self._start()
            tg.create_task(self._ingest(), name="ingest")
            tg.create_task(self._estimate(), name="estimate")
            tg.create_task(self._listen(), name="listen")
            tg.create_task(self._act(), name="act")

    def view(self) -> AgentView:
        state = self.link.state()
        m = self.mission
        faults = tuple(f"{f.type.value}@{f.onset_s:.0f}s"
                       for f in (self.monitor.detector.faults if self.monitor else ()))
        return AgentView(
            vehicle_s=state.time_s, mode=str(state.mode), phase=self.policy.phase,
            mission_items=m.count if m else 0, mission_crc32=m.crc32 if m else 0,
            budgets_from_gcs=m.budgets_from_gcs if m else False, mission_seq=state.mission_seq,
            health=self._health, faults=faults, last_decision=self._last_decision,
            request_id=self.policy.request_id, replans=self.policy.replans, sample=self._sample)

    async def _start(self) -> None:
        state = self.link.state()
        # Request ids must keep rising across restarts (the GCS refuses older ones as stale);
        # the vehicle clock in seconds does that without any state on disk.
        base = int(state.time_s) % 60000
        phase = {Mode.RTL: Phase.RETURNING, Mode.LAND: Phase.LANDING}.get(state.mode, Phase.FLYING)
        # A (re)start counts as a resume: the battery filter starts from a voltage reading under
        # load, and its first band is too wide to call a shortfall on (faults still trigger).
        self.policy = PolicyState(phase=phase, request_id=base, last_resume_s=state.time_s)
        try:
            await self._load_mission()
        except LinkError as exc:
            # Keep serving: the next mission change or LEG_BUDGETS tries again.
            self._log.warning("event=mission_download_failed error=%s", exc)
        self._emit("ready", f"autopilot={state.autopilot} mode={state.mode} phase={phase}")
        self._log.info("event=agent_ready vehicle_s=%.1f mode=%s phase=%s items=%d",
                       state.time_s, state.mode, phase,
                       self.mission.count if self.mission else 0)

    def _flavour(self) -> str:
        """The autopilot's mission flavour (known once the link is ready)."""
        autopilot = self.link.state().autopilot
        return (autopilot or Autopilot.PX4).value

    async def _load_mission(self) -> VehicleMission | None:
        rows = await self.link.download_mission()
        home = self.link.home
        assert home is not None, "wait_ready guarantees home"
        budgets = self._budgets.legs if self._budgets is not None else None
        # The leg being flown starts where the vehicle is (at home before take-off; mid-leg on a
        # restart), not necessarily at the item before it (a replanned mission's first leg).
        here = self._sample.position_enu_m if self._sample is not None else None
        seq = max(self.link.state().mission_seq, 0)
        mission = vehicle_mission(rows, home, self.params, flavour=self._flavour(),
                                  gcs_budgets=budgets, resume_seq=seq, resume_from_enu_m=here)
        if self._budgets is not None and self._budgets.mission_crc32 != mission.crc32:
            mission = vehicle_mission(rows, home, self.params, flavour=self._flavour(),
                                      resume_seq=seq, resume_from_enu_m=here)
        self._install(mission)
        return mission

    def _install(self, mission: VehicleMission) -> None:
        self.mission = mission
        self._emit("mission", f"items={mission.count} crc32={mission.crc32:08x} "
                              f"budgets={'gcs' if mission.budgets_from_gcs else 'model'}")
        self._log.info("event=mission items=%d crc32=%08x budgets=%s", mission.count,
                       mission.crc32, "gcs" if mission.budgets_from_gcs else "model")
        if not mission.items:
            return
        if self.monitor is None:
            b = self.config.battery
            self.monitor = HealthMonitor(
                series_cells=b.series_cells, parallel_cells=b.parallel_cells, cell=self.cell,
                items=mission.items, launch_enu_m=mission.launch_enu_m, params=self.params,
                rng=self._rng, budgets=mission.budgets, filter_params=self._filter)
        # The battery filter and the fault latches outlive a mission change; only the
        # remaining-mission model is about the items (and where the leg resumed on starts).
        self.monitor.mission = AuxiliaryEstimator(
            items=mission.items, launch_enu_m=mission.launch_enu_m, params=self.params,
            budgets=mission.budgets, resume_seq=mission.resume_seq,
            resume_from_enu_m=mission.resume_from_enu_m)

    # --- tasks -------------------------------------------------------------------------------
    async def _ingest(self) -> None:
        async for sample in self.link.samples():
            self._sample = sample
            self._samples.put_nowait(sample)

    async def _estimate(self) -> None:
        next_assess_s = math.nan
        while True:
            sample = await self._samples.get()
            now_s = sample.time_s
            monitor = self.monitor
            if not self.link.state().armed:
                # On the ground nothing flies the plan: no estimate, no fault, no decision
                # (a disarmed vehicle in a hold mode is not hovering on its battery).
                next_assess_s = math.nan
                continue
            if not sample.current_sensed and not self._unsensed_current(now_s):
                continue
            if monitor is not None:
                try:
                    new = monitor.update(sample, now_s)
                except ValueError as exc:
                    # A pack that does not match the configured layout: say so, keep the link.
                    self._log.error("event=sample_rejected vehicle_s=%.1f error=%s", now_s, exc)
                    continue
                for fault in new:
                    self._emit("fault", f"{fault.type.value} magnitude={fault.magnitude:.3g} "
                                        f"onset_s={fault.onset_s:.1f}", vehicle_s=now_s)
                    self._log.info(
                        "event=fault type=%s magnitude=%.3g onset_s=%.1f detected_s=%.1f",
                        fault.type.value, fault.magnitude, fault.onset_s, now_s)
                if math.isnan(next_assess_s):
                    next_assess_s = now_s + self.config.period_s
                due = now_s >= next_assess_s
                if due:
                    while next_assess_s <= now_s:
                        next_assess_s += self.config.period_s  # on the cadence, never drifting
                if new or due:
                    home = self.link.home
                    assert home is not None, "samples come only once home is known"
                    self._health = monitor.assess(now_s).health(home=home)
                    self._log_assessment(self._health)
                    self._inbox.put_nowait(self._health)
            self._inbox.put_nowait(Tick(time_s=now_s))

    def _unsensed_current(self, now_s: float) -> bool:
        """Whether a sample without a measured current is used (its current modelled); said
        once per flight either way."""
        use = self.config.battery.current_fallback == "model"
        if not self._said_unsensed:
            self._said_unsensed = True
            if use:
                self._log.warning("event=current_from_model vehicle_s=%.1f reason='the autopilot "
                                  "measures no current: the performance model's current at the "
                                  "measured voltage is used; a sensed load cannot be told "
                                  "apart'", now_s)
            else:
                self._log.warning("event=no_current vehicle_s=%.1f reason='the autopilot measures "
                                  "no current and battery.current_fallback is none: no health "
                                  "assessment'", now_s)
        return use

    def _log_assessment(self, health: Health) -> None:
        """What the pack has left against what the plan needs: on a real autopilot, the only
        record of the margin a flight landed with."""
        self._log.info(
            "event=assessment vehicle_s=%.1f next_seq=%d battery_time_s=%.0f "
            "battery_time_low_s=%.0f need_time_s=%.0f battery_energy_wh=%.2f "
            "need_energy_wh=%.2f", health.time_s, health.next_seq, health.battery_time_s,
            health.battery_time_low_s, health.need_time_s, health.battery_energy_wh,
            health.need_energy_wh)

    async def _listen(self) -> None:
        async for event in self.link.events():
            self._inbox.put_nowait(event)

    async def _act(self) -> None:
        while True:
            item = await self._inbox.get()
            now_s = self.link.state().time_s
            if isinstance(item, Tick):
                if self.policy.phase in (Phase.WAITING, Phase.FETCHING):
                    await self._decide(item.time_s)
            elif isinstance(item, Health):
                await self._decide(item.time_s, health=item)
            elif isinstance(item, ReplanStatus):
                if (item.request_id == self.policy.request_id and item.item_count > 0
                        and item.state is ReplanState.PLANNING):
                    self._planned_items = item.item_count
                self._emit("status", f"state={item.state.name.lower()} items={item.item_count} "
                                     f"crc32={item.mission_crc32:08x}", request_id=item.request_id)
                await self._decide(now_s, status=item)
            elif isinstance(item, MissionBudgets):
                await self._on_budgets(item)
            elif isinstance(item, MissionChanged):
                await self._on_mission_changed(item)

    # --- decisions ---------------------------------------------------------------------------
    async def _decide(self, now_s: float, *, health: Health | None = None,
                      status: ReplanStatus | None = None,
                      downloaded: DownloadedMission | None = None) -> None:
        decision = decide(self.policy, now_s=now_s, config=self.policy_config(), health=health,
                          status=status, downloaded=downloaded, wall_s=self._wall_clock())
        self.policy = decision.state
        if decision.action.kind is not ActionKind.CONTINUE:
            await self._carry_out(decision, now_s)

    def offer(self, health: Health) -> None:
        """Hand the policy an assessment outside the 10 s cadence, as if the estimator had just
        made it (a benchmark's trigger at a chosen moment)."""
        self._inbox.put_nowait(health)

    def policy_config(self) -> PolicyConfig:
        """The policy's settings, with the wait for a plan stretched by the time an upload with
        its readback needs at the GCS link's round trip (``missions.mavlink.rtt.
        transfer_budget_s``) for a mission as long as this one or, once the GCS has said so, as
        the plan it is uploading, whichever is longer: a slow radio link gets the time its round
        trips take; a link the GCS never answered on, none."""
        policy = self.config.policy
        items = max(self.mission.count if self.mission is not None else 0, self._planned_items)
        extra_s = transfer_budget_s(items, self.link.state().gcs_round_trip_s)
        if extra_s <= 0.0:
            return policy
        return dataclasses.replace(policy, plan_timeout_s=policy.plan_timeout_s + extra_s)

    async def _carry_out(self, decision: Decision, now_s: float) -> None:
        action = decision.action
        self._last_decision = f"{action.kind.value}: {action.reason}" if action.reason \
            else action.kind.value
        self._emit("decision", action.reason, action=action.kind, request_id=action.request_id,
                   vehicle_s=now_s)
        self._log.info("event=decision action=%s reason=%r vehicle_s=%.1f request=%d",
                       action.kind.value, action.reason, now_s, action.request_id)
        for text in operator_messages(action):
            self.link.send_statustext(text)
        if action.kind is ActionKind.HOLD_AND_REQUEST_REPLAN:
            await self._hold_and_request(action)
        elif action.kind is ActionKind.FETCH_MISSION:
            await self._fetch(action, now_s)
        elif action.kind is ActionKind.RESUME:
            await self._resume(action)
        elif action.kind in _MODE_OF:
            self.link.cancel_request()
            await self._command(_MODE_OF[action.kind])

    async def _hold_and_request(self, action: Action) -> None:
        assert action.request is not None
        self._planned_items = 0
        async with asyncio.TaskGroup() as tg:
            tg.create_task(self._command(Mode.HOLD))
            await asyncio.sleep(0)  # the HOLD goes out first; its ACK is awaited meanwhile
            self.link.request_replan(action.request)
            self._emit("request_sent", action.reason, request_id=action.request_id)

    async def _fetch(self, action: Action, now_s: float) -> None:
        home = self.link.home
        try:
            rows = await self.link.download_mission()
        except LinkError as exc:
            self._emit("error", f"download: {exc}")
            self._log.warning("event=replan_download_failed request=%d error=%s",
                              action.request_id, exc)
            await self._decide(now_s, downloaded=DownloadedMission(
                request_id=action.request_id, item_count=-1, mission_crc32=0))
            return
        assert home is not None
        mission = vehicle_mission(rows, home, self.params, flavour=self._flavour())
        self._fetched = mission
        await self._decide(self.link.state().time_s, downloaded=DownloadedMission(
            request_id=action.request_id, item_count=mission.count,
            mission_crc32=mission.crc32))

    async def _resume(self, action: Action) -> None:
        assert self._fetched is not None, "RESUME follows a verified download"
        seq = action.resume_seq
        if self.link.state().autopilot is Autopilot.ARDUPILOT and seq == 0:
            seq = 1  # ArduPilot keeps home at seq 0
        home = self.link.home
        assert home is not None
        # The new mission is flown from the hover point: its first leg is costed (model leg
        # budgets, the speed-loss cruise gate's track) from there, not from home.
        here = self._sample.position_enu_m if self._sample is not None else None
        self._install(vehicle_mission(self._fetched.rows, home, self.params,
                                      flavour=self._flavour(), resume_seq=seq,
                                      resume_from_enu_m=here))
        self._emit("verified", f"items={action.item_count} crc32={action.mission_crc32:08x}",
                   request_id=action.request_id)
        try:
            await self.link.set_current(seq)
        except LinkError as exc:
            self._emit("error", f"set current: {exc}")
            self._log.warning("event=set_current_failed seq=%d error=%s", seq, exc)
        await self._command(Mode.MISSION)

    async def _command(self, mode: Mode) -> None:
        """Command ``mode`` until the autopilot takes it, for at most ``MODE_RETRY_WITHIN_S``
        of wall time: one lost round of attempts on a lossy link must not leave the vehicle
        hovering in the mode it was in (a verified plan never flown, or no return home)."""
        if mode is Mode.HOLD:
            self._emit("hold_sent", "")
        loop = asyncio.get_running_loop()
        give_up_at = loop.time() + MODE_RETRY_WITHIN_S
        while True:
            try:
                await self.link.set_mode(mode)
                break
            except LinkError as exc:
                self._emit("error", f"mode {mode}: {exc}")
                if loop.time() >= give_up_at:
                    self._log.error("event=mode_command_failed mode=%s error=%s gave_up=true",
                                    mode, exc)
                    return
                self._log.warning("event=mode_command_failed mode=%s error=%s retrying=true",
                                  mode, exc)
                await asyncio.sleep(MODE_RETRY_PAUSE_S)
        self._emit("mode_set", str(mode))

    async def _on_budgets(self, budgets: MissionBudgets) -> None:
        self._budgets = budgets
        if self.policy.phase in (Phase.WAITING, Phase.FETCHING):
            return  # a replan is on its way; its own mission replaces this one
        if self.mission is not None and self.mission.crc32 == budgets.mission_crc32:
            home = self.link.home
            assert home is not None
            self._install(vehicle_mission(self.mission.rows, home, self.params,
                                          flavour=self._flavour(), gcs_budgets=budgets.legs,
                                          resume_seq=self.mission.resume_seq,
                                          resume_from_enu_m=self.mission.resume_from_enu_m))
            return
        await self._reload("leg budgets for another mission")

    async def _on_mission_changed(self, change: MissionChanged) -> None:
        if self.policy.phase in (Phase.WAITING, Phase.FETCHING):
            return
        if self.mission is not None and self.mission.count == change.count:
            return
        await self._reload(f"vehicle reports {change.count} items")

    async def _reload(self, why: str) -> None:
        self._log.info("event=mission_reload reason=%r", why)
        try:
            await self._load_mission()
        except LinkError as exc:
            self._log.warning("event=mission_download_failed error=%s", exc)

    def _emit(self, kind: str, detail: str, *, action: ActionKind | None = None,
              request_id: int = 0, vehicle_s: float | None = None) -> None:
        loop = asyncio.get_running_loop()
        when = self.link.state().time_s if vehicle_s is None else vehicle_s
        self._observer(AgentEvent(kind=kind, wall_s=loop.time(), vehicle_s=when, detail=detail,
                                  action=action, request_id=request_id))
