"""From a replan request to the problem the planner solves (step 4 of docs/architecture.md). Pure.

Limits are what the agent says is left, minus what hovering costs until the new mission can
start (the planning deadline, the round trip, and the upload with its readback at the link's
measured round trip), shrunk by the safety margin, which is never
below the agent's own so the agent does not trigger again as soon as the new plan starts.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from gcs.link.messages import ReceivedRequest
from gcs.replan.build import Situation
from gcs.replan.limits import condition_of, hover_before_start_s, limits_for, planning_margin
from gcs.services.store import MissionRecord
from gcs.solvers import DEFAULT_SOLVER
from missions.geo import geodetic_to_enu
from missions.items import Flavour
from missions.performance import FlightCondition, PerformanceParams
from missions.resources import Resources
from missions.scenario import Scenario


@dataclass(frozen=True, slots=True, kw_only=True)
class PlanSettings:
    solver: str = DEFAULT_SOLVER
    mods: str = "ABCD"
    seed: int = 0
    deadline_s: float = 1.5
    margin_frac: float = 0.08
    round_trip_s: float = 2.0

    def __post_init__(self) -> None:
        if not self.deadline_s > 0:
            raise ValueError(f"deadline_s must be > 0 (got {self.deadline_s!r})")
        if not 0 <= self.margin_frac < 1:
            raise ValueError(f"margin_frac must be in [0, 1) (got {self.margin_frac!r})")
        if not self.round_trip_s >= 0:
            raise ValueError(f"round_trip_s must be >= 0 (got {self.round_trip_s!r})")


@dataclass(frozen=True, slots=True, kw_only=True)
class PlanJob:
    """Everything a worker process needs; picklable."""

    system_id: int
    request_id: int
    scenario: Scenario  # waypoint_ids: reached so far, then the originals still ahead
    situation: Situation
    settings: PlanSettings
    flavour: Flavour
    reached: tuple[str, ...]
    deadline_at_s: float  # time.monotonic() by which the plan must be ready
    # The agent's (mean) flight time left once the new mission starts, after the hover: what
    # the plan's own flight time leaves at landing is this less the plan's time (nan: unknown).
    flight_time_s: float = math.nan


def margin_frac(settings: PlanSettings, scenario: Scenario) -> float:
    return planning_margin(gcs_margin_frac=settings.margin_frac,
                           agent_margin_frac=scenario.replanning.agent_margin_frac)


def hover_s(settings: PlanSettings, transfer_s: float = 0.0) -> float:
    """How long the vehicle hovers before a new mission can start (``hover_before_start_s``)."""
    return hover_before_start_s(planning_s=settings.deadline_s,
                                round_trip_s=settings.round_trip_s, transfer_s=transfer_s)


def planning_limits(req: ReceivedRequest, *, params: PerformanceParams,
                    condition: FlightCondition, settings: PlanSettings,
                    margin: float, transfer_s: float = 0.0) -> Resources:
    """The request's limits (``gcs.replan.limits.limits_for``) with the hover the daemon
    expects: its deadline, the round trip and ``transfer_s`` for the upload."""
    return limits_for(req, params=params, condition=condition,
                      hover_s=hover_s(settings, transfer_s), margin=margin)


def mission_view(scenario: Scenario, record: MissionRecord,
                 next_seq: int) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(waypoints reached, originals still ahead) through the mission the vehicle flies now.

    The waypoint of a row counts as reached once the vehicle's next row is past it.
    """
    owners = record.waypoint_of_row
    reached = list(record.reached_before)
    reached += [w for w in owners[:next_seq] if w is not None and w not in reached]
    originals = set(scenario.waypoint_ids)
    ahead = [w for w in owners[next_seq:] if w is not None and w in originals and w not in reached]
    return tuple(reached), tuple(dict.fromkeys(ahead))


def replan_view(scenario: Scenario, *, position_enu_m: object, reached: tuple[str, ...],
                ahead: tuple[str, ...], limits: Resources, condition: FlightCondition
                ) -> tuple[Scenario, Situation]:
    """The scenario as the planner sees it from a hover point (the waypoints reached, then the
    originals still ahead) and the situation to plan from there."""
    view = dataclasses.replace(scenario, waypoint_ids=reached + ahead)
    situation = Situation(position_enu_m=np.asarray(position_enu_m, dtype=np.float64),
                          next_index=len(reached), limits=limits, condition=condition)
    return view, situation


def make_job(req: ReceivedRequest, *, scenario: Scenario, record: MissionRecord,
             settings: PlanSettings, flavour: Flavour, deadline_at_s: float,
             transfer_s: float = 0.0) -> PlanJob:
    params = scenario.vehicle.planner_params
    condition = condition_of(req)
    reached, ahead = mission_view(scenario, record, req.next_seq)
    hover = geodetic_to_enu(scenario.environment.origin,
                            np.array([req.lat_deg, req.lon_deg, req.alt_amsl_m]))
    limits = planning_limits(req, params=params, condition=condition, settings=settings,
                             margin=margin_frac(settings, scenario), transfer_s=transfer_s)
    view, situation = replan_view(scenario, position_enu_m=hover, reached=reached, ahead=ahead,
                                  limits=limits, condition=condition)
    return PlanJob(system_id=req.system_id, request_id=req.request_id, scenario=view,
                   situation=situation, settings=settings, flavour=flavour, reached=reached,
                   deadline_at_s=deadline_at_s,
                   flight_time_s=max(req.remaining_flight_time_s - hover_s(settings, transfer_s), 0.0))
