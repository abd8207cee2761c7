"""The GCS side of a replan, in process: a request's limits, the problem, the plan, the rows.

The daemon's limits (``gcs.replan.limits``): what the agent says is left, minus the hover until
the new mission starts, shrunk by the safety margin. The hover is modelled, not measured (the
round trip plus the planner's nominal time), and the GA stops by generation count, so a seed
always gives the same plan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gcs.planning import plan, route_ids
from gcs.replan.build import build_problem
from gcs.replan.ga import GAParams
from gcs.replan.limits import condition_of, hover_before_start_s, limits_for, planning_margin
from gcs.services.situation import replan_view
from gcs.solvers import DEFAULT_SOLVER
from missions.items import Flavour, ItemRow, mission_to_rows, rows_crc32
from missions.mavlink.replan import ReplanRequest
from missions.plan_items import plan_to_mission
from missions.resources import Resources
from missions.scenario import Scenario


@dataclass(frozen=True, slots=True, kw_only=True)
class PlannerSettings:
    solver: str = DEFAULT_SOLVER
    mods: str = "ABCD"
    max_generations: int = 100  # Table 1's theta_N; early stop (D) may end sooner
    population_size: int = 1000
    planning_s: float = 1.5  # the daemon's deadline: what the vehicle hovers while the GCS plans
    round_trip_s: float = 2.0  # the paper's urban round trip
    gcs_margin_frac: float | None = None  # None: the scenario's
    # The GCS margin is at least the agent's. The risk study lifts the floor to see
    # what margins below it would do.
    floor_at_agent_margin: bool = True

    def __post_init__(self) -> None:
        if self.max_generations < 1 or self.population_size < 2:
            raise ValueError("max_generations must be >= 1 and population_size >= 2")
        for name in ("planning_s", "round_trip_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"PlannerSettings.{name} must be >= 0, got {value!r}")
        if self.gcs_margin_frac is not None and not 0 <= self.gcs_margin_frac < 1:
            raise ValueError(f"gcs_margin_frac must be in [0, 1), got {self.gcs_margin_frac!r}")

    @property
    def hover_s(self) -> float:
        return hover_before_start_s(planning_s=self.planning_s, round_trip_s=self.round_trip_s)

    def margin_frac(self, scenario: Scenario) -> float:
        r = scenario.replanning
        gcs = r.gcs_margin_frac if self.gcs_margin_frac is None else self.gcs_margin_frac
        if not self.floor_at_agent_margin:
            return gcs
        return planning_margin(gcs_margin_frac=gcs, agent_margin_frac=r.agent_margin_frac)


@dataclass(frozen=True, slots=True, kw_only=True)
class PlannedMission:
    feasible: bool
    reward: float
    waypoints: tuple[str, ...]
    rows: tuple[ItemRow, ...]
    crc32: int
    limits: Resources
    generations: int | None = None
    reason: str = ""


def replan(scenario: Scenario, req: ReplanRequest, *, position_enu_m: tuple[float, ...],
           reached: tuple[str, ...], ahead: tuple[str, ...], settings: PlannerSettings,
           seed: int) -> PlannedMission:
    """Plan from ``position_enu_m`` for the originals still ``ahead``; rows in PX4 flavour."""
    params = scenario.vehicle.planner_params
    condition = condition_of(req)
    limits = limits_for(req, params=params, condition=condition, hover_s=settings.hover_s,
                        margin=settings.margin_frac(scenario))
    view, situation = replan_view(scenario, position_enu_m=position_enu_m, reached=reached,
                                  ahead=ahead, limits=limits, condition=condition)
    try:
        built = build_problem(view, situation)
    except ValueError as exc:  # UnreachableError among them: no obstacle-free way from here
        return _no_plan(limits, f"problem: {exc}")
    r = scenario.replanning
    out = plan(built.problem, solver=settings.solver, mods=settings.mods, seed=seed,
               params=GAParams(population_size=settings.population_size, cutoff_m=r.cutoff_m),
               max_generations=settings.max_generations, cutoff_m=r.cutoff_m)
    if not out.feasible:
        return _no_plan(limits, f"no feasible plan ({out.fallback})")
    planned = plan_to_mission(env=scenario.environment, nodes=built.nodes,
                              route_ids=route_ids(built, out), default_dwell_s=r.dwell_s)
    rows = tuple(mission_to_rows(planned.mission, Flavour.PX4))
    return PlannedMission(feasible=True, reward=out.reward, waypoints=out.waypoints, rows=rows,
                          crc32=rows_crc32(rows, Flavour.PX4), limits=limits,
                          generations=out.generations)


def _no_plan(limits: Resources, reason: str) -> PlannedMission:
    return PlannedMission(feasible=False, reward=0.0, waypoints=(), rows=(), crc32=0,
                          limits=limits, reason=reason)
