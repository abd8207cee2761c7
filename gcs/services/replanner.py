"""Replanner: jobs run in the executor (off the event loop), as many at once as it has workers.

The deadline counts from the request's receipt and covers queueing, planning and the upload.
Jobs wait here, not inside the executor, earliest deadline first (which also keeps the largest
lateness smallest when there is more work than workers: everyone a little late rather than some
very late). A worker that frees up gives the next job a search time from ``search_budget``
(planjob.py): the longest with which the jobs queued behind it still make their deadlines, given
what building, the overheads and the upload have been costing lately (the CostModel, learned
from every job and upload), and never more than ``max_search_s``. A job that
finds every worker busy is counted and logged (``event=replan_queued``).
"""

from __future__ import annotations

import asyncio
import bisect
import logging
import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass

from gcs.services.events import log_event
from gcs.services.operator import NoPlan
from gcs.services.planjob import CostModel, JobResult, run_job, search_budget
from gcs.services.requests import Replies
from gcs.services.situation import PlanJob
from missions.mavlink.replan import ReplanReason, ReplanState

log = logging.getLogger(__name__)

WorkerFn = Callable[[PlanJob, float], JobResult]  # (job, search until on time.monotonic)


@dataclass(frozen=True, slots=True, kw_only=True)
class _Handed:
    """A result handed to the uploader, to learn what the upload took from the final status."""

    system_id: int
    request_id: int
    received_s: float
    handed_s: float


class Replanner:
    def __init__(self, *, jobs: asyncio.Queue[PlanJob], results: asyncio.Queue[JobResult],
                 executor: Executor, workers: int, replies: Replies,
                 worker_fn: WorkerFn = run_job, cost: CostModel = CostModel(),  # noqa: B008
                 max_search_s: float | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if workers < 1:
            raise ValueError(f"workers must be >= 1 (got {workers!r})")
        self.jobs = jobs
        self.results = results
        self.executor = executor
        self.workers = workers
        self.replies = replies
        self.worker_fn = worker_fn
        self.cost = cost
        # A cap on any one search: a request alone cannot know that others are about to arrive,
        # and the GA's warm start is most of the plan's reward (bench_fleet: reward / solo).
        self.max_search_s = max_search_s
        self.clock = clock  # time.monotonic: the clock of PlanJob.deadline_at_s
        self.in_flight = 0
        self.queued_total = 0  # jobs that found every worker busy
        self.last: dict[int, JobResult] = {}
        self._waiting: list[tuple[float, int, PlanJob]] = []  # (deadline, arrival no., job)
        self._arrivals = 0
        self._busy_until: dict[int, float] = {}  # dispatch no. -> expected end of its job
        self._handed: list[_Handed] = []
        self._wake = asyncio.Event()

    @property
    def waiting(self) -> int:
        return len(self._waiting)

    async def run(self) -> None:
        async with asyncio.TaskGroup() as tg:
            tg.create_task(self._intake(), name="replan intake")
            while True:
                while not (self._waiting and self.in_flight < self.workers):
                    self._wake.clear()
                    await self._wake.wait()
                _, number, job = self._waiting.pop(0)
                stop_at, budget = self._schedule(job)
                self.in_flight += 1
                self._busy_until[number] = stop_at + self.cost.overhead_s / 2
                tg.create_task(self._plan(job, number, stop_at=stop_at, budget_s=budget))

    async def _intake(self) -> None:
        while True:
            job = await self.jobs.get()
            if self.in_flight >= self.workers or self._waiting:
                self.queued_total += 1
                log_event(log, "replan_queued", sysid=job.system_id, request=job.request_id,
                          in_flight=self.in_flight, waiting=len(self._waiting),
                          workers=self.workers)
            self._arrivals += 1
            bisect.insort(self._waiting, (job.deadline_at_s, self._arrivals, job),
                          key=lambda w: (w[0], w[1]))
            self._wake.set()

    def _schedule(self, job: PlanJob) -> tuple[float, float]:
        """(search until, on the clock; the search time) for the job a worker takes now."""
        self._learn_uploads()
        now = self.clock()
        budget = search_budget(
            now_s=now, deadlines_s=[job.deadline_at_s, *(w[0] for w in self._waiting)],
            busy_until_s=list(self._busy_until.values()), workers=self.workers,
            cost=self.cost, max_search_s=min(job.settings.deadline_s,
                                             self.max_search_s or job.settings.deadline_s))
        return now + self.cost.overhead_s / 2 + self.cost.build_s + budget, budget

    def _learn_uploads(self) -> None:
        """What uploads took: each handed result's final status latency, less its time here."""
        if not self._handed:
            return
        latency = {(e.system_id, e.request_id): e.latency_s
                   for e in self.replies.history.entries() if e.state == "uploaded"}
        still = []
        for h in self._handed:
            took = latency.get((h.system_id, h.request_id))
            if took is None:
                still.append(h)
            else:
                self.cost = self.cost.learn_upload(took - (h.handed_s - h.received_s))
        self._handed = still[-64:]  # a result whose upload failed never reports; keep it bounded

    async def _plan(self, job: PlanJob, number: int, *, stop_at: float, budget_s: float) -> None:
        loop = asyncio.get_running_loop()
        received = job.deadline_at_s - job.settings.deadline_s
        dispatched = self.clock()
        self.replies.advance(job.system_id, job.request_id, now_s=loop.time(),
                             state=ReplanState.PLANNING)
        try:
            result = await loop.run_in_executor(self.executor, self.worker_fn, job, stop_at)
        except Exception as exc:
            log.exception("planning failed for vehicle %d request %d", job.system_id,
                          job.request_id)
            self._no_plan(job, f"planner error: {exc}")
            return
        finally:
            self.in_flight -= 1
            self._busy_until.pop(number, None)
            self._wake.set()
        back = self.clock()
        # What the search ran past its budget (the GA checks between generations, and its first
        # population comes whatever the budget) counts as overhead: it is as fixed as pickling.
        self.cost = self.cost.learn_job(
            build_s=result.build_s,
            overhead_s=(back - dispatched) - result.build_s - min(result.search_s,
                                                                  result.budget_s))
        self.last[job.system_id] = result
        log_event(log, "replan_planned", sysid=job.system_id, request=job.request_id,
                  feasible=result.feasible, reward=result.reward,
                  waypoints=",".join(result.waypoints) or "-", crc32=f"{result.crc32:08x}",
                  waited_s=dispatched - received, budget_s=result.budget_s,
                  scheduled_s=budget_s, build_s=result.build_s, search_s=result.search_s,
                  generations=result.generations, stop=result.stop_reason,
                  planned_s=back - received, est_build_s=self.cost.build_s,
                  est_upload_s=self.cost.upload_s)
        if not result.feasible:
            self._no_plan(job, f"no feasible plan; fallback {result.fallback}")
            return
        self._handed.append(_Handed(system_id=job.system_id, request_id=job.request_id,
                                    received_s=received, handed_s=self.clock()))
        self.results.put_nowait(result)

    def _no_plan(self, job: PlanJob, detail: str) -> None:
        now_s = asyncio.get_running_loop().time()
        if self.replies.advance(job.system_id, job.request_id, now_s=now_s,
                                state=ReplanState.NO_PLAN, reason=ReplanReason.INFEASIBLE,
                                detail=detail):
            self.replies.tell(job.system_id, NoPlan(request_id=job.request_id,
                                                    reason=ReplanReason.INFEASIBLE,
                                                    detail=detail))
