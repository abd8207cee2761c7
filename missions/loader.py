"""Reading environment and scenario YAML into validated, frozen domain objects.

Every problem is reported as ``FILE: FIELD: problem (got VALUE)``; nothing half-loaded escapes.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from missions.bounded import read_bounded, yaml_load, yaml_problem
from missions.environment import Building, Environment, Site, check_footprint
from missions.errors import ScenarioError
from missions.fields import Fields
from missions.geo import GeodeticOrigin
from missions.performance import PLANNER_ESTIMATE, TRUTH, PerformanceParams
from missions.resources import Resources
from missions.scenario import (
    DEFAULT_CELL_CUTOFF_V, BatterySpec, Fault, FaultType, ReplanPoint, ReplanSettings, Scenario,
    VehicleSpec, Wind,
)

DATA_DIR = Path(__file__).resolve().parent / "data"

# The physical bounds every number is checked against (docs/reliability.md lists them); the
# shipped scenarios and environment sit well inside each.
COORD_LIMIT_M = 50_000.0  # |east|, |north| of the area: the reach of the flat local ENU model
OUTSIDE_AREA_M = 200.0  # how far outside the area a replan point or building corner may lie
MAX_ALT_M = 500.0  # above the origin
MAX_DWELL_S = 3600.0
MAX_TIME_S = 86_400.0  # onsets, elapsed time, time limits: one day
MAX_DISTANCE_M = 1_000_000.0  # distance limit: 1,000 km
MAX_ENERGY_WH = 30_000.0  # more than the largest pack the schema admits (14S10P of 50 Ah cells)
MAX_REWARD = 1000.0
MAX_CUTOFF_M = 10_000.0
MAX_KEEP_MINUS = 1000
# Counts: the first graph build in a process grows as (sites + corners)^2 x obstacles; the caps
# admit the largest shipped scenario (city: 800 waypoints, 278 buildings, 6-18 s of CPU).
MAX_WAYPOINTS = 1000
MAX_BUILDINGS = 400
MAX_FOOTPRINT_VERTICES = 8
# The performance model's envelope, per parameter (a multirotor's: kg, W, m/s, m^2).
PERFORMANCE_BOUNDS: dict[str, tuple[float, float]] = {
    "mass_kg": (0.05, 50.0),
    "blade_profile_power_w": (0.0, 10_000.0),
    "induced_power_w": (0.0, 10_000.0),
    "tip_speed_m_s": (10.0, 400.0),
    "hover_induced_velocity_m_s": (0.1, 50.0),
    "parasite_coefficient_w_s3_m3": (0.0, 10.0),
    "climb_efficiency": (0.01, 1.0),
    "avionics_power_w": (0.0, 1000.0),
    "cruise_speed_m_s": (0.1, 40.0),
    "max_speed_m_s": (0.1, 50.0),
    "climb_speed_m_s": (0.1, 20.0),
    "descent_speed_m_s": (0.1, 20.0),
    "drag_area_m2": (0.001, 10.0),
}


def read_yaml(path: Path) -> object:
    """A scenario or environment document, read within missions.bounded's bounds."""
    try:
        text = read_bounded(path).decode("utf-8")
    except OSError as exc:
        raise ScenarioError(file=str(path), field="<file>", problem=f"cannot read: {exc.strerror}")
    except UnicodeDecodeError:
        raise ScenarioError(file=str(path), field="<file>", problem="is not UTF-8 text")
    try:
        return yaml_load(text, file=str(path))
    except yaml.YAMLError as exc:
        line, problem = yaml_problem(exc)
        raise ScenarioError(file=str(path), field=f"line {line}" if line else "<yaml>",
                            problem=problem) from None


def _site(f: Fields, default_alt_m: float) -> Site:
    site = Site(
        id=f.string("id"),
        east_m=f.number("east_m", min_value=-COORD_LIMIT_M, max_value=COORD_LIMIT_M),
        north_m=f.number("north_m", min_value=-COORD_LIMIT_M, max_value=COORD_LIMIT_M),
        alt_m=f.number("alt_m", default_alt_m, min_value=0.0, max_value=MAX_ALT_M),
        dwell_s=(f.number("dwell_s", min_value=0.0, max_value=MAX_DWELL_S) if f.has("dwell_s")
                 else None),
    )
    f.reject_unknown()
    return site


def _building(f: Fields, area: tuple[float, float, float, float]) -> Building:
    bid = f.string("id")
    height = f.number("height_m", min_value=0.0, exclusive_min=True, max_value=1000.0)
    corners = f.raw("footprint_enu_m")
    if isinstance(corners, list) and len(corners) > MAX_FOOTPRINT_VERTICES:
        raise f.error("footprint_enu_m", f"may have at most {MAX_FOOTPRINT_VERTICES} corners",
                      len(corners))
    poly, problem = check_footprint(corners)
    if poly is None:
        raise f.error("footprint_enu_m", problem or "invalid", corners)
    far = _outside_area(area, poly)
    if far is not None:
        raise f.error("footprint_enu_m", f"has a corner more than {OUTSIDE_AREA_M:g} m outside "
                      "the area", far)
    f.reject_unknown()
    return Building(id=bid, height_m=height, footprint_enu_m=poly)


def load_environment(path: Path) -> Environment:
    path = Path(path)
    f = Fields(read_yaml(path), file=str(path))
    if f.string("kind") != "environment":
        raise f.error("kind", "must be 'environment'", f.raw("kind"))
    name = f.string("name")
    o = f.sub("origin")
    origin = GeodeticOrigin(
        lat_deg=o.number("lat_deg", min_value=-89.9, max_value=89.9),
        lon_deg=o.number("lon_deg", min_value=-180.0, max_value=180.0),
        alt_amsl_m=o.number("alt_amsl_m", min_value=-500.0, max_value=9000.0),
    )
    o.reject_unknown()
    a = f.sub("area")
    area = tuple(a.number(k, min_value=-COORD_LIMIT_M, max_value=COORD_LIMIT_M)
                 for k in ("east_min_m", "east_max_m", "north_min_m", "north_max_m"))
    a.reject_unknown()
    if area[1] <= area[0] or area[3] <= area[2]:
        raise f.error("area", "max must exceed min", list(area))
    cruise_alt = f.number("cruise_alt_m", min_value=1.0, max_value=MAX_ALT_M)
    margin = f.number("obstacle_margin_m", min_value=0.0, max_value=100.0)
    clearance = f.number("vertical_clearance_m", 5.0, min_value=0.0, max_value=100.0)
    base = _site(f.sub("base"), 0.0)
    _at_most(f, "buildings", MAX_BUILDINGS)
    buildings = f.each("buildings", lambda b: _building(b, area))  # type: ignore[arg-type]
    _at_most(f, "waypoints", MAX_WAYPOINTS)
    waypoints = f.each("waypoints", lambda s: _site(s, cruise_alt))
    if not waypoints:
        raise f.error("waypoints", "must list at least one waypoint")
    ids = [base.id] + [w.id for w in waypoints]
    dupes = sorted({i for i in ids if ids.count(i) > 1})
    if dupes:
        raise f.error("waypoints", "ids must be unique (base included)", dupes[0])
    bids = [b.id for b in buildings]
    if len(set(bids)) != len(bids):
        raise f.error("buildings", "ids must be unique", next(b for b in bids if bids.count(b) > 1))
    e0, e1, n0, n1 = area
    for i, s in enumerate([base, *waypoints]):
        field = "base" if i == 0 else f"waypoints[{i - 1}]"
        if not (e0 <= s.east_m <= e1 and n0 <= s.north_m <= n1):
            raise f.error(field, "lies outside the area", [s.east_m, s.north_m])
    t = f.sub("trajectories")
    known = set(w.id for w in waypoints)
    trajectories: dict[str, tuple[str, ...]] = {}
    for tname in list(t.data):
        if not isinstance(tname, str) or not tname:
            raise t.error(str(tname), "a trajectory name must be a non-empty string", tname)
        seq = t.items(tname)
        for k, wp in enumerate(seq):
            if not isinstance(wp, str) or wp not in known:
                raise t.error(f"{tname}[{k}]", "is not a waypoint id", wp)
        if len(set(seq)) != len(seq):
            raise t.error(tname, "repeats a waypoint", seq)
        if not seq:
            raise t.error(tname, "is empty")
        trajectories[tname] = tuple(seq)
    f.reject_unknown()
    env = Environment(
        name=name, source=str(path), origin=origin, area_enu_m=area,  # type: ignore[arg-type]
        cruise_alt_m=cruise_alt,
        obstacle_margin_m=margin, vertical_clearance_m=clearance, base=base,
        buildings=tuple(buildings), waypoints=tuple(waypoints), trajectories=trajectories,
    )
    inside = env.blocked_points(np.array([s.enu_m for s in [base, *waypoints]]))
    if inside.any():
        k = int(np.flatnonzero(inside)[0])
        field = "base" if k == 0 else f"waypoints[{k - 1}]"
        raise f.error(field, "lies inside an inflated obstacle", ids[k])
    return env


SCENARIO_DIR = DATA_DIR / "scenarios"


def scenario_names() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def resolve_scenario(name_or_path: str | Path) -> Path:
    """A shipped scenario's name (``default``) or a path to a scenario YAML."""
    candidate = Path(name_or_path)
    if candidate.suffix in (".yaml", ".yml") or candidate.exists():
        return candidate
    named = SCENARIO_DIR / f"{name_or_path}.yaml"
    if named.exists():
        return named
    raise ScenarioError(file=str(name_or_path), field="<scenario>",
                        problem=f"no such scenario file or name (shipped: {', '.join(scenario_names())})")


def _performance(f: Fields, key: str, base: PerformanceParams) -> PerformanceParams:
    if not f.has(key):
        return base
    sub = f.sub(key)
    changes: dict[str, float] = {}
    for name in list(sub.data):
        if name not in PerformanceParams.__dataclass_fields__ or name == "name":
            raise sub.error(name, "is not a performance parameter", sub.data[name])
        lo, hi = PERFORMANCE_BOUNDS[name]
        changes[name] = sub.number(name, min_value=lo, max_value=hi)
    try:
        return replace(base, **changes)
    except ValueError as exc:
        raise f.error(key, str(exc))


def _fault(f: Fields) -> Fault:
    ftype = FaultType(f.string("type", choices=tuple(t.value for t in FaultType)))
    onset = f.number("onset_s", min_value=0.0, max_value=MAX_TIME_S)
    if ftype is FaultType.CELL_LOSS:
        magnitude = float(f.integer("magnitude", 1, min_value=1, max_value=2))
        arrangement = f.string("arrangement", "series", choices=("series", "parallel"))
    elif ftype is FaultType.PARASITIC_LOAD:
        magnitude = f.number("magnitude", min_value=2.0, max_value=10.0)
        arrangement = "series"
    else:
        magnitude = f.number("magnitude", min_value=0.1, max_value=0.4)
        arrangement = "series"
    sensed = f.raw("sensed", True)
    if not isinstance(sensed, bool):
        raise f.error("sensed", "must be true or false", sensed)
    f.reject_unknown()
    return Fault(type=ftype, onset_s=onset, magnitude=magnitude, arrangement=arrangement,
                 sensed=sensed)


def _limits(f: Fields) -> Resources:
    limits = Resources(distance_m=f.number("distance_m", min_value=0.0, max_value=MAX_DISTANCE_M),
                       time_s=f.number("time_s", min_value=0.0, max_value=MAX_TIME_S),
                       energy_wh=f.number("energy_wh", min_value=0.0, max_value=MAX_ENERGY_WH))
    f.reject_unknown()
    return limits


def load_scenario(name_or_path: str | Path) -> Scenario:
    path = resolve_scenario(name_or_path)
    f = Fields(read_yaml(path), file=str(path))
    if f.string("kind") != "scenario":
        raise f.error("kind", "must be 'scenario'", f.raw("kind"))
    name = f.string("name")
    description = f.string("description", "-")
    env_ref = f.string("environment")
    env_path = (path.parent / env_ref) if not Path(env_ref).is_absolute() else Path(env_ref)
    if not env_path.exists():
        raise f.error("environment", "file not found", str(env_path))
    if not env_path.is_file():
        raise f.error("environment", "is not a regular file (a device, FIFO or directory)",
                      str(env_path))
    env = load_environment(env_path)

    v = f.sub("vehicle")
    past = v.integer("past_flights", min_value=0, max_value=1000)
    b = v.sub("battery")
    battery = BatterySpec(series_cells=b.integer("series_cells", min_value=1, max_value=14),
                          parallel_cells=b.integer("parallel_cells", min_value=1, max_value=10),
                          cell_capacity_ah=b.number("cell_capacity_ah", min_value=0.1,
                                                    max_value=50.0),
                          cell_cutoff_v=b.number("cell_cutoff_v", DEFAULT_CELL_CUTOFF_V, min_value=2.0,
                                                 max_value=4.0))
    b.reject_unknown()
    planner = _performance(v, "planner", PLANNER_ESTIMATE)
    truth = _performance(v, "truth", TRUTH)
    v.reject_unknown()

    traj_name = f.string("trajectory", choices=tuple(env.trajectories))
    direction = f.string("direction", "as_listed",
                         choices=("as_listed", "counter_clockwise", "clockwise"))
    ids = env.trajectories[traj_name]
    if direction != "as_listed" and _is_ccw(env, ids) != (direction == "counter_clockwise"):
        ids = tuple(reversed(ids))

    w = f.sub("wind")
    wind = Wind(force_n=w.number("force_n", min_value=0.0, max_value=20.0),
                from_deg=w.number("from_deg", min_value=0.0, max_value=360.0))
    w.reject_unknown()
    fault = _fault(f.sub("fault")) if f.raw("fault", None) is not None else None

    r = f.sub("replanning", {})
    keep = r.raw("keep_originals_minus", 1)
    if keep is not None and (isinstance(keep, bool) or not isinstance(keep, int)
                             or not 0 <= keep <= MAX_KEEP_MINUS):
        raise r.error("keep_originals_minus",
                      f"must be an integer within 0..{MAX_KEEP_MINUS} or null", keep)
    settings = ReplanSettings(
        reward_original=r.number("reward_original", 5.0, min_value=0.0, max_value=MAX_REWARD),
        reward_alternate=r.number("reward_alternate", 1.0, min_value=0.0, max_value=MAX_REWARD),
        cutoff_m=r.number("cutoff_m", 60.0, min_value=0.0, max_value=MAX_CUTOFF_M),
        keep_originals_minus=keep,
        dwell_s=r.number("dwell_s", 90.0, min_value=0.0, max_value=MAX_DWELL_S),
        agent_margin_frac=r.number("agent_margin_frac", 0.05, min_value=0.0, max_value=0.5),
        gcs_margin_frac=r.number("gcs_margin_frac", 0.08, min_value=0.0, max_value=0.5),
        round_trip_s=r.number("round_trip_s", 2.0, min_value=0.0, max_value=60.0),
        deadline_s=r.number("deadline_s", 1.5, min_value=0.05, max_value=600.0),
        max_replans=r.integer("max_replans", 2, min_value=0, max_value=20),
    )
    r.reject_unknown()
    if settings.gcs_margin_frac < settings.agent_margin_frac:
        raise r.error("gcs_margin_frac", "must be at least agent_margin_frac",
                      settings.gcs_margin_frac)

    point = None
    if f.raw("replan_point", None) is not None:
        p = f.sub("replan_point")
        point = ReplanPoint(
            east_m=_near_area(p, "east_m", env.area_enu_m[:2]),
            north_m=_near_area(p, "north_m", env.area_enu_m[2:]),
            alt_m=p.number("alt_m", env.cruise_alt_m, min_value=0.0, max_value=MAX_ALT_M),
            next_index=p.integer("next_index", min_value=0, max_value=len(ids)),
            elapsed_s=p.number("elapsed_s", 0.0, min_value=0.0, max_value=MAX_TIME_S),
            limits=_limits(p.sub("limits")),
        )
        p.reject_unknown()
        if env.blocked_points(np.array([[point.east_m, point.north_m]])).any():
            raise p.error("east_m", "the replanning point lies inside an inflated obstacle",
                          [point.east_m, point.north_m])
    f.reject_unknown()
    vehicle = VehicleSpec(past_flights=past, battery=battery, planner_params=planner,
                          truth_params=truth)
    return Scenario(name=name, source=str(path), description=description, environment=env,
                    vehicle=vehicle, trajectory_name=traj_name, waypoint_ids=ids,
                    direction=direction, wind=wind, fault=fault, replanning=settings,
                    replan_point=point)


def _near_area(f: Fields, key: str, span: tuple[float, float]) -> float:
    """A coordinate at most OUTSIDE_AREA_M outside the area's span along its axis."""
    lo, hi = span[0] - OUTSIDE_AREA_M, span[1] + OUTSIDE_AREA_M
    value = f.number(key, min_value=-math.inf, max_value=math.inf)  # finite; the area bounds it
    if not lo <= value <= hi:
        raise f.error(key, f"lies more than {OUTSIDE_AREA_M:g} m outside the area "
                      f"(within {lo:g}..{hi:g} m)", value)
    return value


def _at_most(f: Fields, key: str, most: int) -> None:
    value = f.data.get(key)
    if isinstance(value, list) and len(value) > most:
        raise f.error(key, f"may list at most {most}", len(value))


def _outside_area(area: tuple[float, float, float, float], points: np.ndarray
                  ) -> list[float] | None:
    """The first point more than OUTSIDE_AREA_M outside the area, or None."""
    e0, e1, n0, n1 = area
    m = OUTSIDE_AREA_M
    far = ((points[:, 0] < e0 - m) | (points[:, 0] > e1 + m)
           | (points[:, 1] < n0 - m) | (points[:, 1] > n1 + m))
    return None if not far.any() else [float(v) for v in points[int(np.flatnonzero(far)[0])]]



def _is_ccw(env: Environment, ids: tuple[str, ...]) -> bool:
    pts = np.array([[env.waypoint(i).east_m, env.waypoint(i).north_m] for i in ids])
    x, y = pts[:, 0], pts[:, 1]
    return float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)) > 0
