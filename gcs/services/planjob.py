"""The CPU part of a replan, run in a worker process: build, plan, turn into mission rows.

Module-level and picklable so a ProcessPoolExecutor can run it; the clock is an argument so the
deadline arithmetic can be tested without waiting.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from gcs.planning import plan, route_ids
from gcs.replan.build import build_problem
from gcs.services.situation import PlanJob
from missions.items import Flavour, ItemRow, mission_to_rows, rows_crc32
from missions.plan_items import plan_to_mission
from missions.resources import Resources

# Kept back from the deadline for turning the plan into rows and getting it to the event loop.
CONVERT_RESERVE_S = 0.05
MIN_SEARCH_S = 0.05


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


def run_job(job: PlanJob, clock: Callable[[], float] = time.monotonic) -> JobResult:
    t0 = clock()
    scenario = job.scenario
    built = build_problem(scenario, job.situation)
    t1 = clock()
    budget_s = max(job.deadline_at_s - t1 - CONVERT_RESERVE_S, MIN_SEARCH_S)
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
        waypoints=outcome.waypoints, flavour=job.flavour, rows=rows, crc32=rows_crc32(list(rows)),
        waypoint_of_row=owners, reached=job.reached, limits=outcome.limits,
        resources_used=outcome.resources_used, build_s=t1 - t0, search_s=t2 - t1,
        convert_s=t3 - t2, generations=outcome.generations,
        stop_reason=str(outcome.extra.get("stop_reason")) if outcome.extra else None,
    )


def warm_up() -> bool:
    """Run in each worker at start so the first request does not pay for imports."""
    return True
