"""Replanner: each job runs in the executor (off the event loop), several vehicles at once.

Jobs beyond the executor's workers wait inside it; that wait is counted and logged, because it
eats into the requester's deadline.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable
from concurrent.futures import Executor

from gcs.link.messages import ReplanReason, ReplanState
from gcs.services.events import log_event
from gcs.services.planjob import JobResult, run_job
from gcs.services.requests import Replies
from gcs.services.situation import PlanJob

log = logging.getLogger(__name__)


class Replanner:
    def __init__(self, *, jobs: asyncio.Queue[PlanJob], results: asyncio.Queue[JobResult],
                 executor: Executor, workers: int, replies: Replies,
                 worker_fn: Callable[[PlanJob], JobResult] = run_job) -> None:
        self.jobs = jobs
        self.results = results
        self.executor = executor
        self.workers = workers
        self.replies = replies
        self.worker_fn = worker_fn
        self.in_flight = 0
        self.queued_total = 0  # jobs that found every worker busy
        self.last: dict[int, JobResult] = {}

    async def run(self) -> None:
        async with asyncio.TaskGroup() as tg:
            while True:
                job = await self.jobs.get()
                tg.create_task(self._plan(job))

    async def _plan(self, job: PlanJob) -> None:
        loop = asyncio.get_running_loop()
        if self.in_flight >= self.workers:
            self.queued_total += 1
            log_event(log, "replan_queued", sysid=job.system_id, request=job.request_id,
                      in_flight=self.in_flight, workers=self.workers)
        self.in_flight += 1
        self.replies.advance(job.system_id, job.request_id, now_s=loop.time(),
                             state=ReplanState.PLANNING)
        try:
            result = await loop.run_in_executor(self.executor, self.worker_fn, job)
        except Exception as exc:
            log.exception("planning failed for vehicle %d request %d", job.system_id,
                          job.request_id)
            self.replies.advance(job.system_id, job.request_id, now_s=loop.time(),
                                 state=ReplanState.NO_PLAN, reason=ReplanReason.INFEASIBLE,
                                 detail=f"planner error: {exc}")
            return
        finally:
            self.in_flight -= 1
        self.last[job.system_id] = result
        log_event(log, "replan_planned", sysid=job.system_id, request=job.request_id,
                  feasible=result.feasible, reward=result.reward,
                  waypoints=",".join(result.waypoints) or "-", build_s=result.build_s,
                  search_s=result.search_s, generations=result.generations,
                  stop=result.stop_reason)
        if not result.feasible:
            self.replies.advance(job.system_id, job.request_id, now_s=loop.time(),
                                 state=ReplanState.NO_PLAN, reason=ReplanReason.INFEASIBLE,
                                 detail=f"no feasible plan; fallback {result.fallback}")
            return
        self.results.put_nowait(result)
