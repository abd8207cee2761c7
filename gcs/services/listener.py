"""Request listener: REPLAN_REQUEST in; refusals, repeats and RECEIVED out; jobs to the replanner.

Also keeps every request in progress alive on the agent's side with its latest status.

A request counts only from an onboard agent (component ``agent_component``, 191 by default) of a
vehicle whose autopilot heartbeat is current and onto which a mission was uploaded: a request
from any other component is ignored (one WARNING per sender), one for a vehicle without a live
autopilot heartbeat or without a recorded mission is REFUSED (no mission).
"""

from __future__ import annotations

import asyncio
import logging
import math
import time
from collections.abc import Callable
from typing import Any

from gcs.link.dispatch import Dispatcher
from gcs.link.messages import ReceivedRequest, received_request
from gcs.link.transfers import RttBook
from gcs.services.operator import Received, Refused
from gcs.services.requests import Replies, Status, Verdict
from gcs.services.situation import PlanJob, PlanSettings, make_job
from gcs.services.store import MissionStore
from gcs.services.validate import Refusal, check_fields, check_mission
from gcs.services.vehicles import VehicleRegistry
from missions.items import Flavour
from missions.mavlink.identity import AGENT_COMPONENT_ID
from missions.mavlink.replan import ReplanReason, ReplanState
from missions.mavlink.rtt import transfer_time_s
from missions.scenario import Scenario

log = logging.getLogger(__name__)


class RequestListener:
    def __init__(self, *, dispatcher: Dispatcher, replies: Replies, registry: VehicleRegistry,
                 store: MissionStore, scenario: Scenario, settings: PlanSettings,
                 jobs: asyncio.Queue[PlanJob], own_system: int, own_component: int,
                 flavour: Flavour | None = None, keepalive_s: float = 0.5,
                 agent_component: int = AGENT_COMPONENT_ID,
                 monotonic: Callable[[], float] = time.monotonic,
                 rtts: RttBook | None = None) -> None:
        self.replies = replies
        self.registry = registry
        self.store = store
        self.scenario = scenario
        self.settings = settings
        self.jobs = jobs
        self.own = (own_system, own_component)
        self.flavour = flavour
        self.keepalive_s = keepalive_s
        self.monotonic = monotonic
        self.agent_component = agent_component
        self._untrusted: set[tuple[int, int]] = set()  # senders already warned about
        self.untrusted_ignored = 0
        self.rtts = RttBook() if rtts is None else rtts
        self._inbox: asyncio.Queue[tuple[ReceivedRequest, float]] = asyncio.Queue()
        self._loop: asyncio.AbstractEventLoop | None = None
        dispatcher.subscribe("REPLAN_REQUEST", self._on_message)

    def _on_message(self, msg: Any, _link: str) -> None:
        if msg.target_system not in (0, self.own[0]) or msg.target_component not in (0, self.own[1]):
            return
        sender = (msg.get_srcSystem(), msg.get_srcComponent())
        if sender[1] != self.agent_component:
            self.untrusted_ignored += 1
            if sender not in self._untrusted:
                self._untrusted.add(sender)
                log.warning("event=untrusted_sender type=REPLAN_REQUEST sender=%d/%d signed=%s: "
                            "ignored, requests come from an onboard agent (component %d) (this "
                            "sender's further requests too, without another line)",
                            *sender, msg.get_signed(), self.agent_component)
            return
        loop = self._loop or asyncio.get_running_loop()
        # Time of arrival, taken here so queueing inside the GCS counts against the deadline.
        self._inbox.put_nowait((received_request(msg), loop.time()))

    async def run(self) -> None:
        self._loop = asyncio.get_running_loop()
        async with asyncio.TaskGroup() as tg:
            tg.create_task(self._keepalive())
            while True:
                req, received_at = await self._inbox.get()
                self.handle(req, received_at)

    def _refuse(self, req: ReceivedRequest, refusal: Refusal, received_at: float, *,
                remember: bool = True) -> None:
        self.replies.send(Status(
            system_id=req.system_id, component_id=req.component_id, request_id=req.request_id,
            state=ReplanState.REFUSED, reason=refusal.reason, received_at_s=received_at,
            detail=refusal.detail), now_s=received_at, remember=remember)
        self.replies.tell(req.system_id, Refused(request_id=req.request_id, reason=refusal.reason,
                                                 detail=refusal.detail))

    def handle(self, req: ReceivedRequest, received_at: float) -> None:
        verdict, last = self.replies.book.classify(req)
        if verdict is Verdict.REPEAT and last is not None:
            self.replies.resend(last)
            return
        if verdict is Verdict.STALE and last is not None:
            self._refuse(req, Refusal(reason=ReplanReason.STALE_REQUEST,
                                      detail=f"request {req.request_id} is older than "
                                             f"{last.request_id}"), received_at, remember=False)
            return
        if verdict is Verdict.BUSY and last is not None:
            self._refuse(req, Refusal(reason=ReplanReason.BUSY,
                                      detail=f"request {last.request_id} is still in progress"),
                         received_at, remember=False)
            return
        # Who asks first (a vehicle whose autopilot is heard), then what is asked.
        vehicle = self.registry.get(req.system_id)
        refusal = None
        if vehicle is None or not self.registry.alive(req.system_id, received_at):
            refusal = Refusal(reason=ReplanReason.NO_MISSION,
                              detail=f"unknown vehicle {req.system_id}: no autopilot heartbeat")
        if refusal is None:
            refusal = check_fields(req, env=self.scenario.environment,
                                   params=self.scenario.vehicle.planner_params)
        record = self.store.get(req.system_id)
        if refusal is None:
            refusal = check_mission(req, record, scenario_name=self.scenario.name)
        if refusal is not None or record is None or vehicle is None:
            assert refusal is not None
            self._refuse(req, refusal, received_at)
            return
        self.replies.send(Status(
            system_id=req.system_id, component_id=req.component_id, request_id=req.request_id,
            state=ReplanState.RECEIVED, received_at_s=received_at), now_s=received_at)
        self.replies.tell(req.system_id, Received(request_id=req.request_id,
                                                  fault_type=req.fault_type,
                                                  fault_magnitude=req.fault_magnitude))
        # The worker process measures the deadline on time.monotonic (the loop's clock too).
        waited = (self._loop.time() if self._loop else received_at) - received_at
        # The hover until the new mission can start includes its upload and readback at the
        # link's measured round trip, for a mission about as long as the one flown now.
        rtt = self.rtts.get(req.system_id)
        transfer_s = transfer_time_s(len(record.waypoint_of_row),
                                     rtt.srtt_s if rtt.measured else math.nan)
        job = make_job(req, scenario=self.scenario, record=record, settings=self.settings,
                       flavour=self.flavour or record.flavour,
                       deadline_at_s=self.monotonic() - waited + self.settings.deadline_s,
                       transfer_s=transfer_s)
        self.jobs.put_nowait(job)

    async def _keepalive(self) -> None:
        loop = asyncio.get_running_loop()
        next_at = loop.time()
        while True:
            next_at += self.keepalive_s
            await asyncio.sleep(max(next_at - loop.time(), 0.0))
            for status in self.replies.book.to_repeat(loop.time()):
                self.replies.resend(status)
