"""The CPU part of a replan, run in a worker process: build, plan, turn into mission rows;
and the pure arithmetic that decides how long each job may search.

``run_job`` is module-level and picklable so a ProcessPoolExecutor can run it; the clock is an
argument so the deadline arithmetic can be tested without waiting.

The deadline counts from receipt and covers the whole service: queueing for a worker, building
the problem, the search, the conversion and the upload with its readback. With more requests
than workers, ``search_budget`` gives the job a worker takes now the longest search with which
the jobs queued behind it still make their deadlines (list scheduling of the queue, earliest
deadline first, every job searching as long), so a burst shrinks everyone's search instead of
the last ones getting none and arriving late. The GA is anytime, so a short search still
returns the best plan found (the warm start at least).
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from gcs.planning import plan, route_ids
from gcs.replan.build import build_problem
from gcs.services.situation import PlanJob
from missions.environment import Environment
from missions.graph import static_cache_len
from missions.items import Flavour, ItemRow, mission_to_rows, rows_crc32
from missions.plan_items import plan_to_mission
from missions.resources import Resources
from missions.trajectory import environment_nodes

# Without a stop time from the scheduler: kept back from the deadline for turning the plan into
# rows, getting it to the event loop and uploading it.
CONVERT_RESERVE_S = 0.05
MIN_SEARCH_S = 0.02


@dataclass(frozen=True, slots=True, kw_only=True)
class CostModel:
    """What a job costs besides its search, in wall seconds, learned from the jobs done.

    ``overhead_s``: dispatch to result back on the loop, less the build and the search budget
    (pickling, the search's overrun, the conversion to rows, the trip back); ``upload_s``: result on the loop to REPLAN_STATUS
    uploaded (upload and readback). Each estimate moves by ``alpha`` of the gap to a new
    measurement, much faster (``alpha_up``) when the measurement is larger, so it sits near the
    recent worst case rather than the mean: these times are heavy-tailed on a loaded machine
    (uploads of 0.25-0.7 s side by side in bench_fleet), and a reserve at the mean misses the
    deadline half the time.
    """

    # First guesses, on the high side of a quiet 2-core machine (build 0.09 s, upload with its
    # readback 0.06-0.1 s); a loaded one soon teaches larger values.
    build_s: float = 0.2
    overhead_s: float = 0.04
    upload_s: float = 0.3
    min_search_s: float = MIN_SEARCH_S
    alpha: float = 0.1
    alpha_up: float = 0.7

    def __post_init__(self) -> None:
        for name in ("build_s", "overhead_s", "upload_s", "min_search_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"CostModel.{name} must be finite and >= 0 (got {value!r})")
        for name in ("alpha", "alpha_up"):
            if not 0 < getattr(self, name) <= 1:
                raise ValueError(f"CostModel.{name} must be in (0, 1] (got {getattr(self, name)!r})")

    def _moved(self, old: float, new: float) -> float:
        if not (math.isfinite(new) and new >= 0):
            return old
        return old + (self.alpha_up if new > old else self.alpha) * (new - old)

    def learn_job(self, *, build_s: float, overhead_s: float) -> CostModel:
        return replace(self, build_s=self._moved(self.build_s, build_s),
                       overhead_s=self._moved(self.overhead_s, overhead_s))

    def learn_upload(self, upload_s: float) -> CostModel:
        return replace(self, upload_s=self._moved(self.upload_s, upload_s))

    @property
    def fixed_s(self) -> float:
        """A job's time on a worker besides its search."""
        return self.overhead_s + self.build_s


def _meets(s: float, *, now_s: float, deadlines_s: Sequence[float],
           busy_until_s: Sequence[float], workers: int, cost: CostModel) -> list[bool]:
    """Which jobs (EDF order) are uploaded by their deadline if each searches ``s``: list
    scheduling on ``workers`` (one free now, the others busy until ``busy_until_s``)."""
    free = [max(t, now_s) for t in busy_until_s][: workers - 1]
    free += [now_s] * (workers - len(free))
    heapq.heapify(free)
    met = []
    for deadline in deadlines_s:
        start = heapq.heappop(free)
        end = start + cost.fixed_s + s
        met.append(end + cost.upload_s <= deadline)
        heapq.heappush(free, end)
    return met


def search_budget(*, now_s: float, deadlines_s: Sequence[float], busy_until_s: Sequence[float],
                  workers: int, cost: CostModel, max_search_s: float) -> float:
    """The search time for the job a worker takes now (``deadlines_s[0]``; the rest are the
    deadlines of the jobs still queued, earliest first).

    The longest search, the same for this job and every queued one, that keeps on time every
    job that can be on time at all (the ones that cannot, even with the shortest search, do not
    drag the others down with them); never more than ``max_search_s``, never less than the
    cost model's minimum. A job already past hope searches the minimum: its plan, late, comes
    soonest that way.
    """
    if workers < 1 or not deadlines_s:
        raise ValueError("search_budget needs a worker and the job being dispatched")

    def met_at(s: float) -> list[bool]:
        return _meets(s, now_s=now_s, deadlines_s=deadlines_s, busy_until_s=busy_until_s,
                      workers=workers, cost=cost)

    lo = cost.min_search_s
    hi = max(max_search_s, lo)
    hopeful = met_at(lo)
    if not hopeful[0]:
        return lo

    def keeps(s: float) -> bool:
        return all(m for m, h in zip(met_at(s), hopeful) if h)

    if keeps(hi):
        return hi
    while hi - lo > 5e-4:  # met_at only loses jobs as s grows, so bisection finds the edge
        mid = (lo + hi) / 2
        if keeps(mid):
            lo = mid
        else:
            hi = mid
    return lo


@dataclass(frozen=True, slots=True, kw_only=True)
class JobResult:
    system_id: int
    request_id: int
    feasible: bool
    fallback: str | None
    reward: float
    route_ids: tuple[str, ...]  # START, waypoints, base
    waypoints: tuple[str, ...]
    flavour: Flavour
    rows: tuple[ItemRow, ...]
    crc32: int
    waypoint_of_row: tuple[str | None, ...]
    reached: tuple[str, ...]
    limits: Resources
    resources_used: Resources
    build_s: float
    search_s: float
    convert_s: float
    generations: int | None
    stop_reason: str | None
    budget_s: float = math.nan  # the search time the job was given once the problem was built
    original_reward: float = math.nan  # what the original waypoints still ahead are worth
    time_left_s: float = math.nan  # flight time expected at landing with this plan


def run_job(job: PlanJob, search_until_s: float | None = None,
            clock: Callable[[], float] = time.monotonic) -> JobResult:
    """Build, search until ``search_until_s`` (on ``clock``; None: the job's deadline less the
    conversion reserve), convert. The search gets at least MIN_SEARCH_S."""
    t0 = clock()
    scenario = job.scenario
    built = build_problem(scenario, job.situation)
    t1 = clock()
    stop_at = job.deadline_at_s - CONVERT_RESERVE_S if search_until_s is None else search_until_s
    budget_s = max(stop_at - t1, MIN_SEARCH_S)
    s = job.settings
    outcome = plan(built.problem, solver=s.solver, mods=s.mods, seed=s.seed, deadline_s=budget_s,
                   cutoff_m=scenario.replanning.cutoff_m)
    t2 = clock()
    rows: tuple[ItemRow, ...] = ()
    owners: tuple[str | None, ...] = ()
    ids: tuple[str, ...] = ()
    if outcome.feasible:
        ids = tuple(route_ids(built, outcome))
        planned = plan_to_mission(env=scenario.environment, nodes=built.nodes,
                                  route_ids=list(ids), default_dwell_s=scenario.replanning.dwell_s)
        rows = tuple(mission_to_rows(planned.mission, job.flavour))
        owners = planned.waypoint_of_item
        if job.flavour is Flavour.ARDUPILOT:
            owners = (None, *owners)
    t3 = clock()
    return JobResult(
        system_id=job.system_id, request_id=job.request_id, feasible=outcome.feasible,
        fallback=outcome.fallback, reward=outcome.reward, route_ids=ids,
        waypoints=outcome.waypoints, flavour=job.flavour, rows=rows, crc32=rows_crc32(rows, job.flavour),
        waypoint_of_row=owners, reached=job.reached, limits=outcome.limits,
        resources_used=outcome.resources_used, build_s=t1 - t0, search_s=t2 - t1,
        convert_s=t3 - t2, generations=outcome.generations,
        stop_reason=str(outcome.extra.get("stop_reason")) if outcome.extra else None,
        budget_s=budget_s,
        original_reward=scenario.replanning.reward_original * len(built.remaining_ids),
        time_left_s=(job.flight_time_s - outcome.resources_used.time_s if outcome.feasible
                     else math.nan),
    )


def warm_up(environment: Environment | None = None) -> bool:
    """Run in each worker at start so the first request pays neither the imports nor, given the
    environment it will plan in, the cold build of its visibility graph (20 ms on `default`,
    seconds on `city`). Returns whether that graph is now cached in this process."""
    if environment is None:
        return False
    environment_nodes(environment)
    return static_cache_len() > 0
