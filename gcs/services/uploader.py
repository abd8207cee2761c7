"""Uploader: a planned mission onto its vehicle, verified by readback, then REPLAN_STATUS uploaded.

As the upload begins, the PLANNING status carries the planned mission's item count, so the agent
can size its wait by it.

The upload is retried until the replan's service deadline: the planning deadline from the
request's receipt, plus the time an upload of these rows with its readback takes over the
vehicle's link at its measured round trip (``missions.mavlink.rtt.transfer_budget_s``, with a
floor of ``TRANSFER_FLOOR_S``), so a slow radio link gets the time its round trips need.
"""

from __future__ import annotations

import asyncio
import logging
import math
import time

from gcs.link.router import Router
from gcs.link.transfers import RttBook, Target, UploadError, upload_verified
from gcs.services.events import log_event
from gcs.services.operator import NoPlan, Uploaded
from gcs.services.planjob import JobResult
from gcs.services.requests import Replies
from gcs.services.store import MissionRecord, MissionStore
from gcs.services.vehicles import VehicleRegistry
from missions.mavlink.replan import ReplanReason, ReplanState
from missions.mavlink.rtt import transfer_budget_s
from missions.mavlink.transfer import ProtocolTimeouts

log = logging.getLogger(__name__)

TRANSFER_FLOOR_S = 10.0


class Uploader:
    def __init__(self, *, results: asyncio.Queue[JobResult], router: Router,
                 registry: VehicleRegistry, store: MissionStore, replies: Replies,
                 scenario_name: str, own_system: int, own_component: int,
                 timeouts: ProtocolTimeouts, rtts: RttBook | None = None,
                 deadline_s: float = 1.5) -> None:
        self.results = results
        self.router = router
        self.registry = registry
        self.store = store
        self.replies = replies
        self.scenario_name = scenario_name
        self.own = (own_system, own_component)
        self.timeouts = timeouts
        self.rtts = RttBook(timeouts) if rtts is None else rtts
        self.deadline_s = deadline_s  # the planning deadline, from the request's receipt

    async def run(self) -> None:
        async with asyncio.TaskGroup() as tg:
            while True:
                result = await self.results.get()
                tg.create_task(self._upload(result))

    async def _upload(self, result: JobResult) -> None:
        loop = asyncio.get_running_loop()
        vehicle = self.registry.get(result.system_id)
        compid = vehicle.autopilot_component if vehicle is not None else 1
        target = Target(system_id=result.system_id, component_id=compid,
                        source_system=self.own[0], source_component=self.own[1],
                        flavour=result.flavour, timeouts=self.timeouts)
        booked = self.replies.book.get(result.system_id)
        received_s = booked.received_at_s if booked is not None else loop.time()
        round_trip_s = self.rtts.get(result.system_id).round_trip_s
        give_up_s = received_s + self.deadline_s + transfer_budget_s(
            len(result.rows), round_trip_s, floor_s=TRANSFER_FLOOR_S)
        # The agent sizes its wait for the plan by the longer of its mission and this one.
        self.replies.revise(result.system_id, result.request_id, now_s=loop.time(),
                            item_count=len(result.rows))
        try:
            done = await upload_verified(self.router, result.rows, target,
                                         give_up_at_s=give_up_s, rtts=self.rtts)
        except UploadError as exc:
            if self.replies.advance(result.system_id, result.request_id, now_s=loop.time(),
                                    state=ReplanState.NO_PLAN,
                                    reason=ReplanReason.UPLOAD_FAILED, detail=exc.detail):
                self.replies.tell(result.system_id, NoPlan(
                    request_id=result.request_id, reason=ReplanReason.UPLOAD_FAILED,
                    detail=exc.detail))
            return
        self.store.put(MissionRecord(
            system_id=result.system_id, flavour=result.flavour, scenario=self.scenario_name,
            crc32=done.crc32, waypoint_of_row=result.waypoint_of_row,
            reached_before=result.reached, kind="replan", request_id=result.request_id,
            uploaded_unix_s=time.time()))
        log_event(log, "mission_uploaded", sysid=result.system_id, request=result.request_id,
                  items=len(done.rows), crc32=f"{done.crc32:08x}", attempts=done.attempts,
                  upload_s=done.upload_s, readback_s=done.readback_s,
                  frames=done.frames_sent, repeated=done.frames_repeated,
                  round_trip_s=done.round_trip_s)
        if self.replies.advance(result.system_id, result.request_id, now_s=loop.time(),
                                state=ReplanState.UPLOADED, item_count=len(done.rows),
                                crc32=done.crc32,
                                reward=result.reward if math.isfinite(result.reward) else math.nan):
            self.replies.tell(result.system_id, Uploaded(
                request_id=result.request_id, reward=result.reward,
                original_reward=result.original_reward, time_left_s=result.time_left_s,
                item_count=len(done.rows)))
