"""One campaign flight in process: the simulator's physics and battery truth, the onboard agent,
and the GCS planner, with no sockets and no wall clock in anything that decides.

Vehicle time drives everything: telemetry at 1 Hz, the agent's 10 s cadence (and, as onboard,
an assessment at once when a fault is newly isolated), and a replan that
answers ``PlannerSettings.hover_s`` after the request (the vehicle hovers meanwhile). The wall
CPU time spent in physics, estimation and planning is measured for the benchmark only (CPU,
not wall, so other load on a shared machine does not inflate it).

The flights of one draw under the agent's policies (rtl, replan at any planner setting) are the
same flight until the agent's first action: same draw, same random streams, and nothing that
differs between them has been consulted yet. ``fly_all`` flies that stretch once and copies the
flight at the first action, so each result equals what ``fly`` gives alone.

The replan request carries the point where the vehicle will hover, its HOLD setpoint (what a
PX4 autopilot publishes as its position target), not where it was when it decided: HOLD brakes
to a stop several metres further along the track, and a plan costed from the decision point
sends the vehicle from the stop point on a line the planner never checked for obstacles.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import ParamSpec, TypeVar

import numpy as np

from campaigns.agent import Agent
from campaigns.draws import Draw, base_scenario, scenario_for
from campaigns.planner import PlannedMission, PlannerSettings, replan
from campaigns.policies import CampaignPolicy, Response, respond, uses_agent
from missions.items import Flavour, ItemRow, rows_crc32
from missions.mavlink.replan import ReplanState, ReplanStatus
from missions.scenario import Scenario
from mavlink_sim import FlightMode, Result, SimVehicle, world_for
from mavlink_sim.plan import original_rows
from mavlink_sim.vehicle.nav_items import Step
from onboard.faults import DetectedFault
from onboard.policy import Action, ActionKind, Decision, DownloadedMission, Phase, decide

P = ParamSpec("P")
T = TypeVar("T")

GROUND_REST_S = 5.0  # the agent starts from a rested pack, as it would before take-off


@dataclass(frozen=True, slots=True, kw_only=True)
class CosimSettings:
    dt_s: float = 0.5  # physics step: 5x cheaper than 0.1 s, flight times within ~1 s
    # ... but the simulator's landing needs small steps: at 0.25 s and more its NAV_LAND
    # approach can circle the touchdown point until the battery dies.
    landing_dt_s: float = 0.1
    sample_period_s: float = 1.0
    assess_period_s: float = 10.0
    max_flight_s: float = 3600.0
    base_scenario: str = "default"
    planner: PlannerSettings = field(default_factory=PlannerSettings)

    def __post_init__(self) -> None:
        for name in ("dt_s", "landing_dt_s", "sample_period_s", "assess_period_s", "max_flight_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"CosimSettings.{name} must be > 0, got {value!r}")


@dataclass(frozen=True, slots=True, kw_only=True)
class DecisionRecord:
    time_s: float  # vehicle time
    action: str
    reason: str


@dataclass(frozen=True, slots=True, kw_only=True)
class Timing:
    """CPU seconds per part of the flight (not part of the result's identity)."""

    physics_s: float = 0.0
    estimation_s: float = 0.0
    planning_s: float = 0.0
    total_s: float = 0.0  # the whole flight: the parts plus setup, bookkeeping and the outcome

    @property
    def other_s(self) -> float:
        return max(self.total_s - self.physics_s - self.estimation_s - self.planning_s, 0.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class FlightResult:
    draw: Draw
    policy: CampaignPolicy
    result: str
    reason: str
    flight_time_s: float
    margin_s: float  # hover endurance left at landing; minus the flight home still owed if failed
    waypoints: tuple[str, ...]  # environment waypoints reached, in order
    reward: float  # of the waypoints reached (originals and alternates at the scenario's rates)
    original_reward: float  # what the whole original trajectory is worth
    detected_s: float  # first fault the agent isolated (vehicle time), NaN if none
    detected: str
    decisions: tuple[DecisionRecord, ...]
    replans: int
    plan_reward: float  # the last plan's reward, NaN without one
    plan_waypoints: tuple[str, ...]
    timing: Timing = field(default_factory=Timing, compare=False)

    @property
    def safe(self) -> bool:
        return self.result == Result.LANDED_AT_BASE.value


@dataclass(slots=True)
class _Pending:
    ready_at_s: float
    request_id: int
    mission: PlannedMission


class _Flight:
    """The loop state of one flight: ``start()``, then ``advance()`` (possibly in stretches)."""

    def __init__(self, d: Draw, policy: CampaignPolicy, settings: CosimSettings) -> None:
        self.cpu_start_s = time.process_time()
        self.draw, self.policy, self.settings = d, policy, settings
        self.scenario: Scenario = scenario_for(d, base_scenario(settings.base_scenario))
        self.vehicle = SimVehicle(world_for(self.scenario), rng=np.random.default_rng([d.seed, 1]),
                                  max_dt_s=settings.dt_s)
        self.vehicle.replace_mission(_original_rows(settings.base_scenario,
                                                    self.scenario.waypoint_ids))
        self.agent = Agent(self.scenario, self.vehicle, seed=d.seed) if uses_agent(policy) \
            else None
        self.route: tuple[str, ...] = self.scenario.waypoint_ids
        self.pending: _Pending | None = None
        self.decisions: list[DecisionRecord] = []
        self.plans: list[PlannedMission] = []
        self.clock = {"physics": 0.0, "estimation": 0.0, "planning": 0.0}
        self.next_sample_s = self.next_assess_s = math.inf

    def run(self) -> FlightResult:
        self.start()
        self.advance()
        return self.result()

    def start(self) -> None:
        """The agent's ground rest, arming and the mission start."""
        s, v = self.settings, self.vehicle
        if self.agent is not None:
            while v.time_s < GROUND_REST_S - 1e-9:
                self._step(s.sample_period_s)
                self._timed("estimation", self.agent.observe, v)
        v.arm()
        v.start_mission()
        self.next_sample_s = v.time_s + s.sample_period_s
        self.next_assess_s = v.time_s + s.assess_period_s

    def advance(self, *, until_action: bool = False) -> Action | None:
        """Fly on to the end; with ``until_action``, stop at the agent's first action instead and
        return it, not yet acted on (None: the flight ended without one)."""
        s, v = self.settings, self.vehicle
        while not v.ended and v.flight_time_s < s.max_flight_s:
            self._step(s.landing_dt_s if _landing(v) else s.dt_s)
            if self.agent is None:
                continue
            if self.pending is not None and v.time_s >= self.pending.ready_at_s - 1e-9:
                self._deliver(self.pending)
                self.pending = None
            new: tuple[DetectedFault, ...] = ()
            if v.time_s >= self.next_sample_s - 1e-9:
                self.next_sample_s += s.sample_period_s
                new = self._timed("estimation", self.agent.observe, v)
            due = v.time_s >= self.next_assess_s - 1e-9
            if due:
                self.next_assess_s += s.assess_period_s
            # Like onboard/agent.py: a newly isolated fault is assessed and decided on at once;
            # otherwise on the 10 s cadence (which a detection does not shift).
            if due or new:
                decision = self._timed("estimation", self.agent.decide, v.time_s)
                if until_action and decision.action.kind is not ActionKind.CONTINUE:
                    return decision.action
                self.act(decision.action)
        return None

    def _step(self, dt_s: float) -> None:
        t0 = time.process_time()
        self.vehicle.step(dt_s)
        self.vehicle.drain_events()
        self.clock["physics"] += time.process_time() - t0

    def _timed(self, part: str, fn: Callable[P, T], *args: P.args, **kwargs: P.kwargs) -> T:
        t0 = time.process_time()
        try:
            return fn(*args, **kwargs)
        finally:
            self.clock[part] += time.process_time() - t0

    def act(self, action: Action) -> None:
        if action.kind is ActionKind.CONTINUE:
            return
        self.decisions.append(DecisionRecord(time_s=self.vehicle.time_s,
                                             action=action.kind.value, reason=action.reason))
        response = respond(self.policy, action.kind)
        if response is Response.RTL:
            self.vehicle.set_mode(FlightMode.RTL)
            assert self.agent is not None
            if self.agent.state.phase is Phase.WAITING:
                # The failsafe answers the trigger itself: no request is outstanding.
                self.agent.state = replace(self.agent.state, phase=Phase.RETURNING)
        elif response is Response.LAND:
            self.vehicle.set_mode(FlightMode.LAND)
        elif response is Response.REPLAN:
            self._request(action)

    def _request(self, action: Action) -> None:
        v, req = self.vehicle, action.request
        assert req is not None
        v.set_mode(FlightMode.HOLD)
        hover = hold_point_enu_m(v)
        reached = v.visited
        originals = set(self.scenario.waypoint_ids)
        ahead = tuple(dict.fromkeys(w for w in self.route if w in originals and w not in reached))
        planner = self.settings.planner
        mission = self._timed(
            "planning", replan, self.scenario, req, position_enu_m=hover,
            reached=reached, ahead=ahead, settings=planner,
            seed=int(np.random.SeedSequence([self.draw.seed, req.request_id]).generate_state(1)[0]))
        self.plans.append(mission)
        self.pending = _Pending(ready_at_s=v.time_s + planner.hover_s,
                                request_id=req.request_id, mission=mission)

    def _deliver(self, pending: _Pending) -> None:
        agent, v = self.agent, self.vehicle
        assert agent is not None
        if agent.state.phase is not Phase.WAITING or agent.state.request_id != pending.request_id:
            return  # the agent gave up waiting (timeout, or home nearly out of reach)
        m, now = pending.mission, v.time_s
        if not m.feasible:
            status = ReplanStatus(request_id=pending.request_id, state=ReplanState.NO_PLAN)
            self._answer(decide(agent.state, now_s=now, config=agent.config, status=status))
            return
        v.replace_mission(m.rows)
        status = ReplanStatus(request_id=pending.request_id, state=ReplanState.UPLOADED,
                              item_count=len(m.rows), mission_crc32=m.crc32)
        self._answer(decide(agent.state, now_s=now, config=agent.config, status=status))
        if agent.state.phase is Phase.FETCHING:
            got = DownloadedMission(request_id=pending.request_id, item_count=len(v.rows),
                                    mission_crc32=rows_crc32(v.rows, Flavour.PX4))
            self._answer(decide(agent.state, now_s=now, config=agent.config, downloaded=got))

    def _answer(self, decision: Decision) -> None:
        agent, v = self.agent, self.vehicle
        assert agent is not None
        agent.state = decision.state
        action = decision.action
        if action.kind is ActionKind.RESUME:
            self.decisions.append(DecisionRecord(time_s=v.time_s, action=action.kind.value,
                                                 reason=action.reason))
            v.start_mission(action.resume_seq)
            agent.new_mission(v)
            self.route = self.plans[-1].waypoints
        elif action.kind is not ActionKind.FETCH_MISSION:
            self.act(action)

    def result(self) -> FlightResult:
        v, sc = self.vehicle, self.scenario
        out = v.outcome()
        r = sc.replanning
        originals = set(sc.waypoint_ids)
        reward = sum(r.reward_original if w in originals else r.reward_alternate
                     for w in dict.fromkeys(out.waypoints))
        if out.result is Result.FAILED:
            margin = -out.distance_to_base_m / sc.vehicle.truth_params.cruise_speed_m_s
        else:
            margin = out.flight_left_s
        first = self.agent.detections[0] if self.agent and self.agent.detections else None
        last = self.plans[-1] if self.plans else None
        return FlightResult(
            draw=self.draw, policy=self.policy, result=out.result.value, reason=out.reason,
            flight_time_s=out.flight_time_s, margin_s=margin, waypoints=out.waypoints,
            reward=float(reward), original_reward=float(r.reward_original * len(originals)),
            detected_s=math.nan if first is None else v.flight_time_at(first.detected_s),
            detected="" if first is None else first.type.value,
            decisions=tuple(self.decisions), replans=len(self.plans),
            plan_reward=math.nan if last is None else last.reward,
            plan_waypoints=() if last is None else last.waypoints,
            timing=Timing(physics_s=self.clock["physics"], estimation_s=self.clock["estimation"],
                          planning_s=self.clock["planning"],
                          total_s=time.process_time() - self.cpu_start_s))


def hold_point_enu_m(v: SimVehicle) -> tuple[float, float, float]:
    """Where a vehicle just put in HOLD will hover: its braking stop, not where it is now."""
    e, n, u = v.hold_point_enu_m
    return (float(e), float(n), float(u))


@lru_cache(maxsize=16)
def _original_rows(base: str, waypoint_ids: tuple[str, ...]) -> tuple[ItemRow, ...]:
    """The original mission's rows depend only on the environment, the loop and the dwell."""
    return original_rows(replace(base_scenario(base), waypoint_ids=waypoint_ids))


def _landing(v: SimVehicle) -> bool:
    if v.mode in (FlightMode.LAND, FlightMode.RTL):
        return True
    items = v.items
    return (v.mode is FlightMode.MISSION and v.current_seq < len(items)
            and items[v.current_seq].step is Step.LAND)


def fly(d: Draw, policy: CampaignPolicy | str, settings: CosimSettings | None = None
        ) -> FlightResult:
    """Fly draw ``d`` under ``policy``: the same draw and settings always give the same result."""
    return _Flight(d, CampaignPolicy(policy), settings or CosimSettings()).run()


def fly_all(d: Draw, runs: Sequence[tuple[CampaignPolicy | str, CosimSettings]]
            ) -> list[FlightResult]:
    """Fly ``d`` once per (policy, settings) in ``runs``, results in that order, each equal to
    ``fly(d, policy, settings)``. Runs with the agent whose settings differ only in the planner
    share the flight up to the agent's first action; its CPU time is charged to the first.
    """
    todo = [(CampaignPolicy(p), s) for p, s in runs]
    out: list[FlightResult | None] = [None] * len(todo)
    groups: dict[CosimSettings, list[int]] = {}
    for k, (policy, s) in enumerate(todo):
        if uses_agent(policy):
            groups.setdefault(replace(s, planner=PlannerSettings()), []).append(k)
        else:
            out[k] = fly(d, policy, s)
    for members in groups.values():
        first, s0 = todo[members[0]]
        trunk = _Flight(d, first, s0)
        trunk.start()
        action = trunk.advance(until_action=True)
        # Everything the flight holds but the scenario, world and settings changes as it flies.
        shared = {id(trunk.scenario): trunk.scenario, id(trunk.vehicle.world): trunk.vehicle.world,
                  id(s0): s0}
        flights = [trunk, *(copy.deepcopy(trunk, dict(shared)) for _ in members[1:])]
        for k, f in zip(members, flights, strict=True):
            f.policy, f.settings = todo[k]
            if f is not trunk:
                f.clock = dict.fromkeys(f.clock, 0.0)
                f.cpu_start_s = time.process_time()
            if action is not None:
                f.act(action)
                f.advance()
            out[k] = f.result()
    return [r for r in out if r is not None]
