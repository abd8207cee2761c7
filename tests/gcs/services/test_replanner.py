"""The replanner's queue: never more jobs in the executor than workers, earliest deadline first,
and a burst's searches shrunk so the queued jobs keep their deadlines from receipt."""

from __future__ import annotations

import asyncio
import dataclasses
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import pytest

from gcs.replan.build import situation_from_scenario
from gcs.services.events import ReplanHistory
from gcs.services.planjob import CostModel, JobResult
from gcs.services.replanner import Replanner
from gcs.services.requests import Replies, RequestBook
from gcs.services.situation import PlanJob, PlanSettings
from missions.items import Flavour
from missions.mavlink.identity import AGENT_COMPONENT_ID
from missions.resources import Resources
from missions.scenario import Scenario

NONE = Resources(distance_m=0.0, time_s=0.0, energy_wh=0.0)
COST = CostModel(build_s=0.0, overhead_s=0.0, upload_s=0.1, min_search_s=0.01)


class _NoRouter:
    def send_to(self, system_id: int, msg: Any) -> None:
        return None

    def send_to_autopilot(self, system_id: int, msg: Any) -> None:
        return None


@dataclasses.dataclass
class FakeWorker:
    """Sleeps until the stop time it is given (at most ``cap_s``), recording what it was asked."""

    cap_s: float = 10.0
    calls: list[tuple[int, float, float]] = dataclasses.field(default_factory=list)
    running: int = 0
    most: int = 0
    lock: threading.Lock = dataclasses.field(default_factory=threading.Lock)

    def __call__(self, job: PlanJob, stop_at_s: float) -> JobResult:
        now = time.monotonic()
        with self.lock:
            self.calls.append((job.system_id, now, stop_at_s))
            self.running += 1
            self.most = max(self.most, self.running)
        time.sleep(min(max(stop_at_s - now, 0.0), self.cap_s))
        with self.lock:
            self.running -= 1
        return JobResult(
            system_id=job.system_id, request_id=job.request_id, feasible=True, fallback=None,
            reward=1.0, route_ids=(), waypoints=(), flavour=job.flavour, rows=(), crc32=0,
            waypoint_of_row=(), reached=(), limits=NONE, resources_used=NONE, build_s=0.0,
            search_s=time.monotonic() - now, convert_s=0.0, generations=0, stop_reason="deadline",
            budget_s=stop_at_s - now)


def _job(scenario: Scenario, system_id: int, deadline_at_s: float,
         deadline_s: float = 1.5) -> PlanJob:
    return PlanJob(system_id=system_id, request_id=1, scenario=scenario,
                   situation=situation_from_scenario(scenario),
                   settings=PlanSettings(deadline_s=deadline_s), flavour=Flavour.PX4,
                   reached=(), deadline_at_s=deadline_at_s)


def _serve(worker: FakeWorker, jobs: list[PlanJob], *, workers: int,
           stagger: list[float] | None = None) -> list[JobResult]:
    async def main() -> list[JobResult]:
        q: asyncio.Queue[PlanJob] = asyncio.Queue()
        out: asyncio.Queue[JobResult] = asyncio.Queue()
        replies = Replies(_NoRouter(), RequestBook(), ReplanHistory())  # type: ignore[arg-type]
        with ThreadPoolExecutor(max_workers=workers) as pool:
            rp = Replanner(jobs=q, results=out, executor=pool, workers=workers, replies=replies,
                           worker_fn=worker, cost=COST)
            task = asyncio.create_task(rp.run())
            for k, job in enumerate(jobs):
                if stagger:
                    await asyncio.sleep(stagger[k])
                q.put_nowait(job)
            got = [await asyncio.wait_for(out.get(), 10.0) for _ in jobs]
            task.cancel()
            with pytest.raises(asyncio.CancelledError):
                await task
        return got
    return asyncio.run(main())


def test_a_burst_on_one_worker_is_served_within_every_deadline(
        default_scenario: Scenario) -> None:
    """Four requests received together, 0.8 s deadlines, one worker: the searches shrink so that
    each job ends by its deadline less the upload estimate (the last ones no later either)."""
    now = time.monotonic()
    jobs = [_job(default_scenario, n, now + 0.8, deadline_s=0.8) for n in range(1, 5)]
    worker = FakeWorker()
    _serve(worker, jobs, workers=1)
    assert [c[0] for c in worker.calls] == [1, 2, 3, 4]
    budgets = [stop - start for _, start, stop in worker.calls]
    assert budgets[0] < 0.8 - 0.1 - 0.05  # not the whole deadline: three jobs wait behind it
    for _, _, stop in worker.calls:
        assert stop <= now + 0.8 - 0.1 + 0.02  # the stop times all fit before the upload


def test_never_more_jobs_in_the_executor_than_workers(default_scenario: Scenario) -> None:
    """Six jobs at once on two workers: at most two run; all six come back."""
    now = time.monotonic()
    worker = FakeWorker(cap_s=0.05)
    got = _serve(worker, [_job(default_scenario, n, now + 1.5) for n in range(1, 7)], workers=2)
    assert worker.most <= 2
    assert sorted(r.system_id for r in got) == [1, 2, 3, 4, 5, 6]


def test_the_earliest_deadline_goes_first(default_scenario: Scenario) -> None:
    """While the one worker is busy, a later-received job with an earlier deadline overtakes."""
    now = time.monotonic()
    jobs = [_job(default_scenario, 1, now + 1.5), _job(default_scenario, 2, now + 3.0),
            _job(default_scenario, 3, now + 1.0)]
    worker = FakeWorker(cap_s=0.2)
    _serve(worker, jobs, workers=1, stagger=[0.0, 0.02, 0.02])
    assert [c[0] for c in worker.calls] == [1, 3, 2]


def test_the_upload_estimate_is_learned_from_the_final_statuses(
        default_scenario: Scenario) -> None:
    """A result handed to the uploader whose UPLOADED status comes 0.4 s later teaches the cost
    model that uploads take about that long (seen when the next job is scheduled)."""
    from gcs.services.requests import Status
    from missions.mavlink.replan import ReplanState

    async def main() -> float:
        loop = asyncio.get_running_loop()
        q: asyncio.Queue[PlanJob] = asyncio.Queue()
        out: asyncio.Queue[JobResult] = asyncio.Queue()
        replies = Replies(_NoRouter(), RequestBook(), ReplanHistory())  # type: ignore[arg-type]
        with ThreadPoolExecutor(max_workers=1) as pool:
            rp = Replanner(jobs=q, results=out, executor=pool, workers=1, replies=replies,
                           worker_fn=FakeWorker(cap_s=0.01), cost=COST)
            task = asyncio.create_task(rp.run())
            for n in (1, 2):
                now = loop.time()
                replies.send(Status(system_id=n, component_id=AGENT_COMPONENT_ID, request_id=1,
                                    state=ReplanState.RECEIVED, received_at_s=now), now_s=now)
                q.put_nowait(_job(default_scenario, n, now + 1.5))
                await asyncio.wait_for(out.get(), 5.0)
                handed = loop.time()
                replies.advance(n, 1, now_s=handed + 0.4, state=ReplanState.UPLOADED)
            task.cancel()
            with pytest.raises(asyncio.CancelledError):
                await task
        return rp.cost.upload_s

    learned = asyncio.run(main())
    assert COST.upload_s < learned <= 0.4 + 0.05
