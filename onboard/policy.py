"""The decision policy (pure): when to hold and ask for a new plan, when to resume, when to give up.

``decide(state, now_s=..., health=..., status=..., downloaded=..., config=...)`` returns the next
state and one action; the agent calls it every 10 s of vehicle time and whenever a
REPLAN_STATUS or a mission download arrives (replanning steps 3 and 6, docs/architecture.md):

- trigger on a newly isolated fault, or when the battery's end of discharge (its low band) falls
  short of the rest of the mission plus ``margin_frac`` (only once the battery estimate has
  settled: for its first minutes the band is the filter's prior, not a measurement); one replan per fault; after a trigger the
  shortfall trigger re-arms only once the estimate clears need plus margin plus hysteresis (a
  mission short even without margin triggers regardless), and never sooner than
  ``min_replan_interval_s`` after a resume; at most ``max_replans`` per flight;
- resume only on an UPLOADED status for the request in flight whose count and CRC32 match the
  downloaded mission; a mismatch, NO_PLAN, REFUSED, a status for another request, the plan
  timeout (vehicle time), or a battery that could soon no longer reach home -> RTL, or LAND when
  home is already out of reach. The vehicle never hovers until the battery dies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import StrEnum

from missions.mavlink.replan import ReplanFault, ReplanRequest, ReplanState, ReplanStatus
from missions.scenario import FaultType
from onboard.telemetry import Home


class Phase(StrEnum):
    FLYING = "flying"
    WAITING = "waiting"  # holding, REPLAN_REQUEST sent, no plan yet
    FETCHING = "fetching"  # UPLOADED arrived; downloading the mission to verify it
    RETURNING = "returning"
    LANDING = "landing"


class ActionKind(StrEnum):
    CONTINUE = "continue"
    HOLD_AND_REQUEST_REPLAN = "hold_and_request_replan"
    FETCH_MISSION = "fetch_mission"
    RESUME = "resume"
    RTL = "rtl"
    LAND = "land"


_WIRE = {FaultType.CELL_LOSS: ReplanFault.CELL_LOSS,
         FaultType.PARASITIC_LOAD: ReplanFault.PARASITIC_LOAD,
         FaultType.SPEED_LOSS: ReplanFault.SPEED_LOSS}


@dataclass(frozen=True, slots=True, kw_only=True)
class PolicyConfig:
    margin_frac: float = 0.05
    hysteresis_frac: float = 0.03
    max_replans: int = 2
    plan_timeout_s: float = 30.0  # vehicle time: holding costs the battery
    # ... and never less wall time than this: planning and the upload are wall-time work, and a
    # simulator's sped-up clock would otherwise leave the GCS a fraction of a second.
    min_plan_wait_wall_s: float = 5.0
    min_replan_interval_s: float = 60.0
    home_margin_frac: float = 0.15
    resume_seq: int = 0  # PX4 flavour: the new mission's first item

    def __post_init__(self) -> None:
        for name in ("margin_frac", "hysteresis_frac", "home_margin_frac",
                     "min_replan_interval_s", "min_plan_wait_wall_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"PolicyConfig.{name} must be >= 0, got {value!r}")
        if not (math.isfinite(self.plan_timeout_s) and self.plan_timeout_s > 0):
            raise ValueError(f"PolicyConfig.plan_timeout_s must be > 0, got {self.plan_timeout_s!r}")
        if self.max_replans < 0:
            raise ValueError(f"PolicyConfig.max_replans must be >= 0, got {self.max_replans!r}")


@dataclass(frozen=True, slots=True, kw_only=True)
class FaultReport:
    """A fault as the policy sees it; ``key`` tells repeats of one fault from a new one."""

    type: FaultType
    magnitude: float
    key: str


@dataclass(frozen=True, slots=True, kw_only=True)
class Health:
    """The estimates the policy weighs (from ``monitor.Assessment.health()``)."""

    time_s: float
    position_enu_m: tuple[float, float, float]  # about home (up: the height above it)
    home: Home  # what places the position on the globe, for a replan request
    next_seq: int
    battery_time_s: float
    battery_time_std_s: float
    battery_time_low_s: float  # the low end of the band: what the triggers compare
    battery_energy_wh: float
    battery_energy_std_wh: float
    need_time_s: float
    need_energy_wh: float
    home_time_s: float
    home_energy_wh: float
    ground_speed_m_s: float  # the cruise ground speed achievable now
    wind_east_m_s: float = 0.0
    wind_north_m_s: float = 0.0
    speed_factor: float = 1.0
    parasitic_power_w: float = 0.0
    faults: tuple[FaultReport, ...] = ()
    # False while the battery band is still mostly the filter's prior: no shortfall call on it.
    battery_settled: bool = True
    # When the pack will no longer deliver the mission's peak power: a mission must end by then.
    # Not a limit on the way home (whose legs are not the mission's), only on plans.
    power_deadline_s: float = math.inf

    def short_of(self, need_time_s: float, need_energy_wh: float, margin: float) -> bool:
        energy_low = self.battery_energy_wh - self.battery_energy_std_wh
        return (self.battery_time_low_s < need_time_s * (1.0 + margin)
                or energy_low < need_energy_wh * (1.0 + margin))


@dataclass(frozen=True, slots=True, kw_only=True)
class DownloadedMission:
    """What the agent read back from the vehicle after an UPLOADED status."""

    request_id: int
    item_count: int
    mission_crc32: int


@dataclass(frozen=True, slots=True, kw_only=True)
class Action:
    kind: ActionKind
    reason: str = ""
    request: ReplanRequest | None = None
    request_id: int = 0
    item_count: int = 0
    mission_crc32: int = 0
    resume_seq: int = 0


@dataclass(frozen=True, slots=True, kw_only=True)
class PolicyState:
    phase: Phase = Phase.FLYING
    request_id: int = 0  # the last request id used (0: none yet)
    replans: int = 0
    handled_faults: frozenset[str] = field(default_factory=frozenset)
    shortfall_armed: bool = True
    waiting_since_s: float = math.nan
    waiting_since_wall_s: float = math.nan
    last_resume_s: float = -math.inf
    expected_count: int = 0
    expected_crc32: int = 0


@dataclass(frozen=True, slots=True, kw_only=True)
class Decision:
    state: PolicyState
    action: Action


CONTINUE = Action(kind=ActionKind.CONTINUE)


def decide(state: PolicyState, *, now_s: float, config: PolicyConfig,
           health: Health | None = None, status: ReplanStatus | None = None,
           downloaded: DownloadedMission | None = None, wall_s: float = math.nan) -> Decision:
    """The next state and action; call with whatever is new (any of the inputs may be None).
    ``now_s`` is the vehicle clock; ``wall_s`` a monotonic wall clock, for the least wall time
    a plan is waited for (nan: vehicle time alone, as in a co-simulation)."""
    if state.phase in (Phase.RETURNING, Phase.LANDING):
        if state.phase is Phase.RETURNING and health is not None and not _home_reachable(
                health, 0.0):
            return Decision(state=replace(state, phase=Phase.LANDING),
                            action=Action(kind=ActionKind.LAND, reason="home out of reach"))
        return Decision(state=state, action=CONTINUE)
    if state.phase in (Phase.WAITING, Phase.FETCHING):
        return _waiting(state, now_s, wall_s, config, health, status, downloaded)
    return _flying(state, now_s, wall_s, config, health)


def _flying(state: PolicyState, now_s: float, wall_s: float, config: PolicyConfig,
            health: Health | None) -> Decision:
    if health is None:
        return Decision(state=state, action=CONTINUE)
    armed = state.shortfall_armed or not health.short_of(
        health.need_time_s, health.need_energy_wh, config.margin_frac + config.hysteresis_frac)
    state = replace(state, shortfall_armed=armed)
    fresh = [f for f in health.faults if f.key not in state.handled_faults]
    # The hysteresis keeps a plan that sits inside the margin band from triggering again and
    # again; a plan the battery cannot finish even without margin (the GCS's limits are energy
    # and time, not what an aged pack can still deliver on the last headwind leg) is acted on.
    outright = (health.short_of(health.need_time_s, health.need_energy_wh, 0.0)
                or health.power_deadline_s < health.need_time_s)
    short = (health.battery_settled
             and now_s - state.last_resume_s >= config.min_replan_interval_s
             and (outright or (armed and health.short_of(
                 health.need_time_s, health.need_energy_wh, config.margin_frac))))
    if not fresh and not short:
        return Decision(state=state, action=CONTINUE)
    handled = state.handled_faults | {f.key for f in fresh}
    reason = f"fault {fresh[0].type.value}" if fresh else "battery short of the mission"
    if state.replans >= config.max_replans:
        return _fallback(replace(state, handled_faults=handled), health, config,
                         f"{reason}; no replans left")
    request_id = state.request_id + 1
    fault_type, magnitude = ((_WIRE[fresh[0].type], fresh[0].magnitude) if fresh
                             else (ReplanFault.RUL_SHORT, health.need_time_s
                                   - health.battery_time_low_s))
    lat_deg, lon_deg, alt_amsl_m = health.home.to_geodetic(health.position_enu_m)
    request = ReplanRequest(
        request_id=request_id, time_boot_ms=int(round(now_s * 1000.0)),
        lat_deg=lat_deg, lon_deg=lon_deg, alt_amsl_m=alt_amsl_m, next_seq=health.next_seq,
        remaining_distance_m=health.battery_time_s * health.ground_speed_m_s,
        remaining_distance_std_m=health.battery_time_std_s * health.ground_speed_m_s,
        remaining_flight_time_s=min(health.battery_time_s, health.power_deadline_s),
        remaining_flight_time_std_s=health.battery_time_std_s,
        remaining_energy_wh=health.battery_energy_wh,
        remaining_energy_std_wh=health.battery_energy_std_wh,
        fault_type=fault_type, fault_magnitude=magnitude,
        wind_north_m_s=health.wind_north_m_s, wind_east_m_s=health.wind_east_m_s,
        speed_factor=health.speed_factor, parasitic_power_w=health.parasitic_power_w,
    )
    new_state = replace(state, phase=Phase.WAITING, request_id=request_id,
                        replans=state.replans + 1, handled_faults=handled,
                        shortfall_armed=False, waiting_since_s=now_s,
                        waiting_since_wall_s=wall_s)
    return Decision(state=new_state, action=Action(
        kind=ActionKind.HOLD_AND_REQUEST_REPLAN, reason=reason, request=request,
        request_id=request_id))


def _waiting(state: PolicyState, now_s: float, wall_s: float, config: PolicyConfig,
             health: Health | None, status: ReplanStatus | None,
             downloaded: DownloadedMission | None) -> Decision:
    if status is not None and status.request_id < state.request_id:
        # The GCS repeats a final status for a few seconds (lossy links): a late repeat for an
        # earlier request says nothing about this one.
        status = None
    if status is not None:
        if status.request_id != state.request_id:
            return _fallback(state, health, config,
                             f"status for request {status.request_id}, not {state.request_id}")
        if status.state in (ReplanState.NO_PLAN, ReplanState.REFUSED):
            return _fallback(state, health, config, f"GCS answered {status.state.name}")
        if status.state is ReplanState.UPLOADED and state.phase is Phase.WAITING:
            state = replace(state, phase=Phase.FETCHING, expected_count=status.item_count,
                            expected_crc32=status.mission_crc32)
            return Decision(state=state, action=Action(
                kind=ActionKind.FETCH_MISSION, request_id=state.request_id,
                item_count=status.item_count, mission_crc32=status.mission_crc32))
    if downloaded is not None and state.phase is Phase.FETCHING:
        if (downloaded.request_id != state.request_id
                or downloaded.item_count != state.expected_count
                or downloaded.mission_crc32 != state.expected_crc32):
            return _fallback(state, health, config, "downloaded mission does not match the status")
        return Decision(
            state=replace(state, phase=Phase.FLYING, last_resume_s=now_s, waiting_since_s=math.nan),
            action=Action(kind=ActionKind.RESUME, reason="mission verified",
                          request_id=state.request_id, item_count=downloaded.item_count,
                          mission_crc32=downloaded.mission_crc32, resume_seq=config.resume_seq))
    wall_left = wall_s - state.waiting_since_wall_s < config.min_plan_wait_wall_s  # nan: False
    if now_s - state.waiting_since_s >= config.plan_timeout_s and not wall_left:
        return _fallback(state, health, config, "no plan before the timeout")
    if health is not None and not _home_reachable(health, config.home_margin_frac):
        return _fallback(state, health, config, "holding longer would strand the vehicle")
    return Decision(state=state, action=CONTINUE)


def _home_reachable(health: Health, margin: float) -> bool:
    return not health.short_of(health.home_time_s, health.home_energy_wh, margin)


def _fallback(state: PolicyState, health: Health | None, config: PolicyConfig,
              reason: str) -> Decision:
    if health is not None and not _home_reachable(health, 0.0):
        return Decision(state=replace(state, phase=Phase.LANDING),
                        action=Action(kind=ActionKind.LAND, reason=f"{reason}; home out of reach"))
    return Decision(state=replace(state, phase=Phase.RETURNING),
                    action=Action(kind=ActionKind.RTL, reason=reason))
