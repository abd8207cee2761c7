"""The simulated multirotor: flight modes, mission following, battery truth, faults, outcome.

Pure: no I/O, no clock of its own. ``step(dt_s)`` advances vehicle time; commands are plain
method calls that answer with a CommandResult; what happened comes back as Events (the link turns
them into STATUSTEXT and MISSION_ITEM_REACHED, the truth log records them). The fault's onset
counts from take-off, so a vehicle that waits on the ground for its GCS is not penalised.
"""

from __future__ import annotations

import math
from enum import StrEnum

import numpy as np

from missions.graph import UnreachableError, build_paths
from missions.items import ItemRow
from missions.mission import GeoPoint
from missions.performance import AIR_DENSITY_KG_M3, GRAVITY_M_S2, FlightCondition, hover_power_w
from mavlink_sim.battery import Fault as PackFault
from mavlink_sim.battery import apply_fault as apply_pack_fault
from mavlink_sim.battery import endurance, step as step_pack
from mavlink_sim.vehicle.faults import FlightPenalty, apply_to_pack, describe, flight_penalty
from mavlink_sim.vehicle.nav_items import NavItem, Step, to_nav_items
from mavlink_sim.vehicle.physics import (
    ARRIVAL_M,
    Kinematics,
    Limits,
    Vec3,
    brake,
    flight_power_w,
    horizontal_distance_m,
    move_toward,
    obstacle_hit,
    stopping_distance_m,
    turn_speed_m_s,
)
from mavlink_sim.vehicle.records import (
    Event,
    FlightMode,
    Outcome,
    Result,
    Severity,
    Snapshot,
)
from mavlink_sim.vehicle.wind import Gust, step_gust, wind_at
from mavlink_sim.vehicle.world import World

DEFAULT_TAKEOFF_ALT_M = 2.5  # PX4's MIS_TAKEOFF_ALT
ARMED_IDLE_W = 20.0  # props spinning on the ground, on top of the avionics
AT_BASE_M = 5.0
VISIT_RADIUS_M = 1.5
MAX_DT_S = 0.1


class CommandResult(StrEnum):
    ACCEPTED = "accepted"
    DENIED = "denied"
    FAILED = "failed"


class SimVehicle:
    """One vehicle in one world. ``home_at_seq0``: the ArduPilot convention for mission rows."""

    def __init__(self, world: World, *, rng: np.random.Generator, home_at_seq0: bool = False,
                 max_dt_s: float = MAX_DT_S) -> None:
        self.world = world
        self.home_at_seq0 = home_at_seq0
        self._rng = rng
        self._max_dt_s = max_dt_s
        self.time_s = 0.0
        self.kin = Kinematics(position_enu_m=world.home_enu_m)
        self.mode = FlightMode.HOLD
        self.armed = False
        self.landed = True
        self.failure: str | None = None
        self.pack = world.new_pack(rng)
        self.gust = Gust()
        self.rows: tuple[ItemRow, ...] = ()
        self.items: tuple[NavItem, ...] = ()
        self.current_seq = 0
        self.mission_finished = False
        self.heading_deg = 0.0
        self.power_w = 0.0
        self.penalty = FlightPenalty()
        self.takeoff_time_s: float | None = None
        self.fault_onset_s: float | None = None
        self._hold_left_s: float | None = None
        self._item_started = False
        self._item_target: Vec3 | None = None
        self._item_exit_m_s = 0.0
        self._route: list[Vec3] = []
        self._hold_point: Vec3 = world.home_enu_m
        self._takeoff_alt_up_m = world.ground_up_m + DEFAULT_TAKEOFF_ALT_M
        self._speed_m_s: float | None = None
        self._events: list[Event] = []
        self._visited: list[str] = []
        self._reached = 0
        self._outcome: Outcome | None = None
        self._home_lla = tuple(float(v) for v in world.env.to_geodetic(np.array(world.home_enu_m)))

    # --- inspection -------------------------------------------------------------------------
    @property
    def home(self) -> GeoPoint:
        """Where the vehicle took off: what ArduPilot's mission row 0 reads back as."""
        lat, lon, alt = self._home_lla
        return GeoPoint(lat_deg=lat, lon_deg=lon, alt_amsl_m=alt)

    @property
    def airborne(self) -> bool:
        return not self.landed

    @property
    def position_enu_m(self) -> Vec3:
        return self.kin.position_enu_m

    @property
    def hold_point_enu_m(self) -> Vec3:
        """Where HOLD keeps the vehicle: its braking stop once put in HOLD, not where it is."""
        return self._hold_point

    @property
    def visited(self) -> tuple[str, ...]:
        """The scenario waypoints reached so far, in order."""
        return tuple(self._visited)

    @property
    def holding(self) -> bool:
        """Hovering in place under HOLD (the clock's cue to drop to real time)."""
        return self.mode is FlightMode.HOLD and self.airborne and not self._route

    @property
    def ended(self) -> bool:
        """Landed after a flight, or failed (the outcome is then final)."""
        return self._outcome is not None

    @property
    def flight_time_s(self) -> float:
        return 0.0 if self.takeoff_time_s is None else self.time_s - self.takeoff_time_s

    def drain_events(self) -> list[Event]:
        out, self._events = self._events, []
        return out

    def cruise_speed_m_s(self) -> float:
        p = self.world.truth
        wanted = p.cruise_speed_m_s if self._speed_m_s is None else self._speed_m_s
        return min(wanted, p.max_speed_m_s) * self.penalty.speed_factor

    def limits(self) -> Limits:
        p = self.world.truth
        return Limits(speed_m_s=self.cruise_speed_m_s(), climb_m_s=p.climb_speed_m_s,
                      descent_m_s=p.descent_speed_m_s)

    def wind_en_m_s(self) -> tuple[float, float]:
        return wind_at(self.world.wind, self.gust)

    def hover_power_w(self) -> float:
        """Holding position in the mean wind with the current fault: the endurance load."""
        w = self.world.wind
        cond = FlightCondition(wind_east_m_s=w.mean_east_m_s, wind_north_m_s=w.mean_north_m_s,
                               extra_power_w=self.penalty.extra_power_w)
        return hover_power_w(self.world.truth, cond)

    # --- commands ---------------------------------------------------------------------------
    def arm(self) -> CommandResult:
        if self.failure is not None or self.pack.at_cutoff:
            return CommandResult.DENIED
        if self.armed:
            return CommandResult.ACCEPTED
        if not self.landed:
            return CommandResult.DENIED
        self.armed = True
        self._event("armed", "Armed")
        return CommandResult.ACCEPTED

    def disarm(self, *, force: bool = False) -> CommandResult:
        if not self.armed:
            return CommandResult.ACCEPTED
        if self.airborne and not force:
            return CommandResult.DENIED
        if self.airborne:
            self._fail("disarmed in flight")
            return CommandResult.ACCEPTED
        self.armed = False
        self._event("disarmed", "Disarmed")
        return CommandResult.ACCEPTED

    def takeoff(self, alt_rel_m: float = math.nan) -> CommandResult:
        if self.failure is not None or not self.armed or self.airborne:
            return CommandResult.DENIED
        if math.isfinite(alt_rel_m):
            if not 0.5 <= alt_rel_m <= 500.0:
                return CommandResult.DENIED
            self._takeoff_alt_up_m = self.world.ground_up_m + alt_rel_m
        self._set_mode(FlightMode.TAKEOFF)
        return CommandResult.ACCEPTED

    def set_mode(self, mode: FlightMode) -> CommandResult:
        if self.failure is not None:
            return CommandResult.DENIED
        if mode is FlightMode.TAKEOFF:
            return self.takeoff()
        if mode is FlightMode.MISSION and not any(i.step is not Step.SKIP for i in self.items):
            return CommandResult.DENIED
        if mode is FlightMode.RTL and self.airborne:
            self._route = self._route_home()
        if mode is FlightMode.HOLD:
            self._route = []
            self._hold_point = self._stopping_point()
        if mode is FlightMode.MISSION:
            self._item_started = False
            self.mission_finished = self.current_seq >= len(self.items)
        self._set_mode(mode)
        return CommandResult.ACCEPTED

    def start_mission(self, first_seq: int | None = None) -> CommandResult:
        if first_seq is not None and first_seq != self.current_seq:
            if self.set_current(first_seq) is not CommandResult.ACCEPTED:
                return CommandResult.DENIED
        return self.set_mode(FlightMode.MISSION)

    def set_current(self, seq: int) -> CommandResult:
        if not 0 <= seq < len(self.items):
            return CommandResult.DENIED
        self.current_seq = seq
        self._hold_left_s = None
        self._item_started = False
        self.mission_finished = False
        self._event("current", f"Mission current item {seq}", seq=seq)
        return CommandResult.ACCEPTED

    def reposition(self, east_m: float, north_m: float, up_m: float) -> CommandResult:
        """Fly straight to a point and hold there (PX4's DO_REPOSITION in HOLD)."""
        if self.failure is not None or self.landed:
            return CommandResult.DENIED
        e, n, u = self.position_enu_m
        target = (east_m if math.isfinite(east_m) else e, north_m if math.isfinite(north_m) else n,
                  up_m if math.isfinite(up_m) else u)
        self._set_mode(FlightMode.HOLD)
        self._route = [target]
        self._hold_point = target
        return CommandResult.ACCEPTED

    def replace_mission(self, rows: tuple[ItemRow, ...]) -> None:
        """A completed upload: the new items, current seq 0; the mode is left as it is."""
        self.rows = tuple(rows)
        self.items = to_nav_items(self.rows, self.world.env, home_at_seq0=self.home_at_seq0)
        self.current_seq = 0
        self._hold_left_s = None
        self._item_started = False
        self.mission_finished = not self.items
        self._event("mission", f"New mission: {len(self.items)} items")

    # --- time -------------------------------------------------------------------------------
    def step(self, dt_s: float) -> None:
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        pieces = max(1, math.ceil(dt_s / self._max_dt_s - 1e-9))
        for _ in range(pieces):
            self._substep(dt_s / pieces)

    def _substep(self, dt: float) -> None:
        self.time_s += dt
        if self.failure is not None:
            self.power_w = 0.0
            return
        fault = self.world.fault
        if (fault is not None and self.fault_onset_s is None and self.takeoff_time_s is not None
                and self.flight_time_s >= fault.onset_s):
            self._inject(fault)
        self.gust = step_gust(self.gust, self.world.wind, dt_s=dt, rng=self._rng)
        if self.armed:
            self._move(dt)
        self.power_w = self._power()
        self.pack = step_pack(self.pack, power_w=self.power_w, dt_s=dt)
        self._check(dt)

    def _inject(self, fault: object) -> None:
        assert self.world.fault is not None
        self.pack = apply_to_pack(self.pack, self.world.fault)
        self.penalty = flight_penalty(self.world.fault, self.world.truth)
        self.fault_onset_s = self.time_s
        self._event("fault", f"Fault: {describe(self.world.fault)}", Severity.WARNING)

    def inject(self, fault: PackFault | FlightPenalty, *, description: str) -> None:
        """A fault from now on, beside the world's own: one on the pack (any group or cell, as
        the onboard benchmark draws them) or a flight penalty (a propulsion fault)."""
        if isinstance(fault, FlightPenalty):
            self.penalty = fault
        else:
            self.pack = apply_pack_fault(self.pack, fault)
        self._event("fault", f"Fault: {description}", Severity.WARNING)

    def _power(self) -> float:
        p = self.world.truth
        if not self.armed:
            return p.avionics_power_w
        if self.landed:
            return p.avionics_power_w + ARMED_IDLE_W
        return flight_power_w(self.kin.velocity_enu_m_s, self.wind_en_m_s(), p,
                              extra_w=self.penalty.extra_power_w)

    def _check(self, dt: float) -> None:
        e, n, u = self.position_enu_m
        ground = self.world.ground_up_m
        if self.landed and self.armed and u > ground + 0.1:
            self.landed = False
            if self.takeoff_time_s is None:
                self.takeoff_time_s = self.time_s - dt
            self._event("takeoff", "Takeoff")
        if self.airborne:
            hit = obstacle_hit(self.world.obstacles, e, n)
            if hit is not None:
                self._fail(f"collision: entered inflated obstacle {hit}")
                return
        if self.pack.at_cutoff:
            self._fail(f"battery cut-off: a cell fell below {self.pack.bank.cutoff_v:.2f} V")
            return
        if self.airborne and u <= ground + 1e-6 and self.kin.velocity_enu_m_s[2] <= 0:
            self._touchdown()
        vx, vy, _ = self.kin.velocity_enu_m_s
        if math.hypot(vx, vy) > 0.5:
            self.heading_deg = math.degrees(math.atan2(vx, vy)) % 360.0

    # --- motion -----------------------------------------------------------------------------
    def _move(self, dt: float) -> None:
        mode = self.mode
        if mode is FlightMode.TAKEOFF:
            e, n, _ = self.position_enu_m
            self.kin, done = move_toward(self.kin, (e, n, self._takeoff_alt_up_m), self.limits(),
                                         exit_speed_m_s=0.0, dt_s=dt)
            if done:
                self._hold_point = self.position_enu_m
                self._set_mode(FlightMode.HOLD)
        elif mode is FlightMode.MISSION:
            self._fly_mission(dt)
        elif mode is FlightMode.RTL:
            if self.landed:
                return
            if self._follow_route(dt):
                self._set_mode(FlightMode.LAND)
        elif mode is FlightMode.LAND:
            if self.airborne:
                self.kin = brake(self.kin, self.limits(), dt_s=dt,
                                 vertical_m_s=-self.world.truth.descent_speed_m_s)
                self._clamp_ground()
        elif self.airborne:  # HOLD
            if self._route:
                if self._follow_route(dt):
                    self._hold_point = self.position_enu_m
            else:
                self.kin, _ = move_toward(self.kin, self._hold_point, self.limits(),
                                          exit_speed_m_s=0.0, dt_s=dt)

    def _clamp_ground(self) -> None:
        e, n, u = self.position_enu_m
        ground = self.world.ground_up_m
        if u < ground:
            vx, vy, vz = self.kin.velocity_enu_m_s
            self.kin = Kinematics(position_enu_m=(e, n, ground), velocity_enu_m_s=(vx, vy, vz))

    def _follow_route(self, dt: float) -> bool:
        """Fly the route's points in turn; True once the last is reached."""
        if not self._route:
            return True
        target = self._route[0]
        exit_v = 0.0
        if len(self._route) > 1:
            exit_v = turn_speed_m_s(self.cruise_speed_m_s(), self.position_enu_m, target,
                                    self._route[1])
        self.kin, done = move_toward(self.kin, target, self.limits(), exit_speed_m_s=exit_v,
                                     dt_s=dt)
        if done:
            self._route.pop(0)
        return not self._route

    def _route_home(self) -> list[Vec3]:
        """The obstacle-free path home at the current altitude (straight when clear)."""
        e, n, u = self.position_enu_m
        home = self.world.home_enu_m
        here = np.array([[e, n, u], [home[0], home[1], u]])
        try:
            path = build_paths(self.world.env, ("HERE", "HOME"), here).path(0, 1)
        except UnreachableError:
            path = here
        return [(float(p[0]), float(p[1]), u) for p in path[1:]]

    def _stopping_point(self) -> Vec3:
        e, n, u = self.position_enu_m
        vx, vy, _ = self.kin.velocity_enu_m_s
        speed = math.hypot(vx, vy)
        if speed < 1e-6 or self.landed:
            return (e, n, u)
        reach = stopping_distance_m(speed, self.limits().accel_m_s2)
        ahead = self._item_target if self.mode is FlightMode.MISSION else (
            self._route[0] if self._route else None)
        if ahead is not None:
            # Never past the point being flown to: beyond a bend may lie an obstacle.
            reach = min(reach, horizontal_distance_m(self.position_enu_m, ahead))
        return (e + vx / speed * reach, n + vy / speed * reach, u)

    # --- missions ---------------------------------------------------------------------------
    def _fly_mission(self, dt: float) -> None:
        for _ in range(64):  # instant items (speed, skip) chain within one step
            if self.mission_finished or self.current_seq >= len(self.items):
                self._finish_mission()
                if self.airborne:
                    self.kin, _ = move_toward(self.kin, self._hold_point, self.limits(),
                                              exit_speed_m_s=0.0, dt_s=dt)
                return
            item = self.items[self.current_seq]
            if item.step is Step.SKIP:
                self._advance()
                continue
            if item.step is Step.SPEED:
                self._speed_m_s = item.speed_m_s
                self._advance()
                continue
            if item.step is Step.RTL:
                self._reach(item)
                self.mission_finished = True
                self._route = self._route_home() if self.airborne else []
                self._set_mode(FlightMode.RTL)
                return
            if item.step is Step.DELAY:
                if self._dwell(item.hold_s, dt):
                    self._advance()
                return
            self._fly_item(item, dt)
            return

    def _target_of(self, item: NavItem) -> Vec3:
        e, n, u = self.position_enu_m
        up = item.up_m if math.isfinite(item.up_m) else u
        if item.step is Step.TAKEOFF:
            return (e, n, up)
        if item.step is Step.LAND:
            return (item.east_m, item.north_m, u) if item.has_position else (e, n, u)
        return (item.east_m if item.has_position else e, item.north_m if item.has_position else n,
                up)

    def _next_position(self, after: int) -> Vec3 | None:
        for it in self.items[after + 1:]:
            if it.step in (Step.SKIP, Step.SPEED):
                continue
            if it.step is Step.WAYPOINT and it.has_position:
                return self._target_of(it)
            return None
        return None

    def _fly_item(self, item: NavItem, dt: float) -> None:
        if not self._item_started:
            self._item_started = True
            self._hold_left_s = None
            self._item_target = self._target_of(item)
            self._item_exit_m_s = 0.0
            nxt = self._next_position(self.current_seq)
            if item.step is Step.WAYPOINT and item.hold_s <= 0 and nxt is not None:
                self._item_exit_m_s = turn_speed_m_s(self.cruise_speed_m_s(), self.position_enu_m,
                                                     self._item_target, nxt)
        target = self._item_target
        assert target is not None
        if self._hold_left_s is not None:
            if self._dwell(self._hold_left_s, dt):
                self._advance()
            return
        if self.landed and item.step is not Step.LAND:
            # Implicit take-off: climb where it stands before heading out.
            e, n, _ = self.position_enu_m
            self.kin, _ = move_toward(self.kin, (e, n, target[2]), self.limits(),
                                      exit_speed_m_s=0.0, dt_s=dt)
            return
        if item.step is Step.LAND:
            if horizontal_distance_m(self.position_enu_m, target) > ARRIVAL_M:
                self.kin, _ = move_toward(self.kin, target, self.limits(), exit_speed_m_s=0.0,
                                          dt_s=dt)
            else:
                self.kin = brake(self.kin, self.limits(), dt_s=dt,
                                 vertical_m_s=-self.world.truth.descent_speed_m_s)
                self._clamp_ground()
            return
        if self.landed:
            return
        e0, n0, u0 = self.position_enu_m
        ground = self.world.ground_up_m
        if item.step is not Step.TAKEOFF and u0 < ground + 1.0 and target[2] > u0:
            # Climb clear of the ground before going anywhere.
            self.kin, _ = move_toward(self.kin, (e0, n0, target[2]), self.limits(),
                                      exit_speed_m_s=0.0, dt_s=dt)
            return
        self.kin, done = move_toward(self.kin, target, self.limits(),
                                     exit_speed_m_s=self._item_exit_m_s, dt_s=dt)
        if not done:
            return
        self._reach(item)
        hold = math.inf if item.step is Step.LOITER else item.hold_s
        if hold > 0:
            self._hold_left_s = hold
            self._hold_point = target
        else:
            self._advance()

    def _dwell(self, seconds: float, dt: float) -> bool:
        """Hover at the hold point; True once ``seconds`` (counted from the first call) pass."""
        left = seconds if self._hold_left_s is None else self._hold_left_s
        if self.airborne:
            self.kin, _ = move_toward(self.kin, self._hold_point, self.limits(),
                                      exit_speed_m_s=0.0, dt_s=dt)
        left -= dt
        self._hold_left_s = left
        return left <= 0

    def _reach(self, item: NavItem) -> None:
        self._reached += 1
        self._event("reached", f"Reached item {item.seq}", seq=item.seq)
        if item.step is Step.WAYPOINT and item.has_position:
            for w in self.world.env.waypoints:
                if math.hypot(w.east_m - item.east_m, w.north_m - item.north_m) <= VISIT_RADIUS_M:
                    if not self._visited or self._visited[-1] != w.id:
                        self._visited.append(w.id)
                    break

    def _advance(self) -> None:
        self.current_seq += 1
        self._hold_left_s = None
        self._item_started = False
        self._item_target = None
        if self.current_seq >= len(self.items):
            self._finish_mission()
        else:
            self._event("current", f"Mission current item {self.current_seq}",
                        seq=self.current_seq)

    def _finish_mission(self) -> None:
        if not self.mission_finished:
            self.mission_finished = True
            self.current_seq = min(self.current_seq, max(len(self.items) - 1, 0))
            self._hold_point = self.position_enu_m
            self._event("finished", "Mission finished")

    # --- ends -------------------------------------------------------------------------------
    def _touchdown(self) -> None:
        e, n, _ = self.position_enu_m
        self.kin = Kinematics(position_enu_m=(e, n, self.world.ground_up_m))
        self.landed = True
        self.armed = False
        if self.mode is FlightMode.MISSION and self.current_seq < len(self.items):
            item = self.items[self.current_seq]
            if item.step is Step.LAND:
                self._reach(item)
                self.mission_finished = True
        self._event("landed", "Landed")
        self._event("disarmed", "Disarmed")
        self._outcome = self._make_outcome(None)

    def _fail(self, reason: str) -> None:
        self.failure = reason
        e, n, _ = self.position_enu_m
        self.kin = Kinematics(position_enu_m=(e, n, self.world.ground_up_m))
        self.armed = False
        self.landed = True
        self._event("failed", f"Flight failed: {reason}", Severity.CRITICAL)
        self._outcome = self._make_outcome(reason)

    def outcome(self) -> Outcome:
        """How the flight ended (the last landing or the failure), or NOT_FINISHED so far."""
        return self._outcome if self._outcome is not None else self._make_outcome(None)

    def _make_outcome(self, failure: str | None) -> Outcome:
        e, n, u = self.position_enu_m
        home = self.world.home_enu_m
        to_base = math.hypot(e - home[0], n - home[1])
        lat, lon, _ = (float(v) for v in self.world.env.to_geodetic(np.array([e, n, u])))
        if failure is not None:
            result, reason, left = Result.FAILED, failure, 0.0
        elif self.landed and self.takeoff_time_s is not None:
            result = Result.LANDED_AT_BASE if to_base <= AT_BASE_M else Result.LANDED_ELSEWHERE
            reason = f"landed {to_base:.1f} m from base"
            left = endurance(self.pack, power_w=self.hover_power_w()).time_s
        else:
            result, reason = Result.NOT_FINISHED, "in flight" if self.airborne else "not flown"
            left = endurance(self.pack, power_w=self.hover_power_w()).time_s
        return Outcome(
            result=result, reason=reason, time_s=self.time_s, flight_time_s=self.flight_time_s,
            east_m=e, north_m=n, up_m=u, lat_deg=lat, lon_deg=lon, distance_to_base_m=to_base,
            soc=self.pack.soc, voltage_v=self.pack.voltage_v,
            energy_drawn_wh=self.pack.energy_drawn_wh, flight_left_s=left,
            waypoints=tuple(self._visited), items_reached=self._reached,
            fault_onset_s=None if self.fault_onset_s is None else self.flight_time_at(
                self.fault_onset_s),
        )

    def flight_time_at(self, time_s: float) -> float:
        return time_s - (self.takeoff_time_s or 0.0)

    # --- helpers ----------------------------------------------------------------------------
    def _set_mode(self, mode: FlightMode) -> None:
        if mode is not self.mode:
            self.mode = mode
            self._event("mode", f"Mode {mode.value.upper()}", Severity.NOTICE)

    def _event(self, kind: str, text: str, severity: Severity = Severity.INFO,
               seq: int = -1) -> None:
        self._events.append(Event(time_s=self.time_s, kind=kind, text=text, severity=severity,
                                  seq=seq))

    def snapshot(self) -> Snapshot:
        e, n, u = self.position_enu_m
        vx, vy, vz = self.kin.velocity_enu_m_s
        env = self.world.env
        lat, lon, alt = (float(v) for v in env.to_geodetic(np.array([e, n, u])))
        home = self.world.home_enu_m
        hlat, hlon, halt = self._home_lla
        we, wn = self.wind_en_m_s()
        ae, an = vx - we, vy - wn
        airspeed = math.hypot(ae, an) if self.airborne else 0.0
        roll = pitch = 0.0
        p = self.world.truth
        if self.airborne:
            h = math.radians(self.heading_deg)
            fwd = ae * math.sin(h) + an * math.cos(h)
            right = ae * math.cos(h) - an * math.sin(h)
            k = 0.5 * AIR_DENSITY_KG_M3 * p.drag_area_m2 / (p.mass_kg * GRAVITY_M_S2)
            pitch = -math.atan(k * fwd * abs(fwd))
            roll = math.atan(k * right * abs(right))
        pack = self.pack
        nominal = self.world.nominal_capacity_ah
        remaining = 100.0 * (1.0 - pack.measured_charge_drawn_ah / nominal)
        hover = self.hover_power_w()
        throttle = 0 if not self.airborne else int(max(0, min(100, 50 * self.power_w / hover)))
        return Snapshot(
            time_s=self.time_s, east_m=e, north_m=n, up_m=u, local_north_m=n - home[1],
            local_east_m=e - home[0], lat_deg=lat, lon_deg=lon,
            alt_amsl_m=alt, alt_rel_m=u - home[2], v_east_m_s=vx, v_north_m_s=vy, v_up_m_s=vz,
            heading_deg=self.heading_deg, roll_rad=roll, pitch_rad=pitch, airspeed_m_s=airspeed,
            throttle_pct=throttle, mode=self.mode, armed=self.armed, landed=self.landed,
            failed=self.failure is not None, voltage_v=pack.voltage_v,
            cell_voltages_v=pack.cell_voltages_v, measured_current_a=pack.measured_current_a,
            measured_charge_ah=pack.measured_charge_drawn_ah,
            coulomb_remaining_pct=int(round(max(0.0, min(100.0, remaining)))),
            temperature_c=pack.temperature_c, true_soc=pack.soc, true_power_w=self.power_w,
            mission_seq=self.current_seq, mission_count=len(self.rows),
            mission_finished=self.mission_finished, home_lat_deg=hlat, home_lon_deg=hlon,
            home_alt_amsl_m=halt,
        )
