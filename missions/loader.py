"""Reading environment and scenario YAML into validated, frozen domain objects.

Every problem is reported as ``FILE: FIELD: problem (got VALUE)``; nothing half-loaded escapes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from missions.environment import Building, Environment, Site, check_footprint
from missions.errors import ScenarioError
from missions.fields import Fields
from missions.geo import GeodeticOrigin

DATA_DIR = Path(__file__).resolve().parent / "data"


def read_yaml(path: Path) -> object:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(file=str(path), field="<file>", problem=f"cannot read: {exc.strerror}")
    except UnicodeDecodeError:
        raise ScenarioError(file=str(path), field="<file>", problem="is not UTF-8 text")
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "<yaml>"
        raise ScenarioError(file=str(path), field=where, problem=f"invalid YAML: {exc}")


def _site(f: Fields, default_alt_m: float) -> Site:
    site = Site(
        id=f.string("id"),
        east_m=f.number("east_m"),
        north_m=f.number("north_m"),
        alt_m=f.number("alt_m", default_alt_m, min_value=0.0, max_value=500.0),
    )
    f.reject_unknown()
    return site


def _building(f: Fields) -> Building:
    bid = f.string("id")
    height = f.number("height_m", min_value=0.0, exclusive_min=True, max_value=1000.0)
    poly, problem = check_footprint(f.raw("footprint_enu_m"))
    if poly is None:
        raise f.error("footprint_enu_m", problem or "invalid", f.raw("footprint_enu_m"))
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
    area = (a.number("east_min_m"), a.number("east_max_m"),
            a.number("north_min_m"), a.number("north_max_m"))
    a.reject_unknown()
    if area[1] <= area[0] or area[3] <= area[2]:
        raise f.error("area", "max must exceed min", list(area))
    cruise_alt = f.number("cruise_alt_m", min_value=1.0, max_value=500.0)
    margin = f.number("obstacle_margin_m", min_value=0.0, max_value=100.0)
    clearance = f.number("vertical_clearance_m", 5.0, min_value=0.0, max_value=100.0)
    base = _site(f.sub("base"), 0.0)
    buildings = f.each("buildings", _building)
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
        seq = t.items(tname)
        for k, wp in enumerate(seq):
            if wp not in known:
                raise t.error(f"{tname}[{k}]", "is not a waypoint id", wp)
        if len(set(seq)) != len(seq):
            raise t.error(tname, "repeats a waypoint", seq)
        if not seq:
            raise t.error(tname, "is empty")
        trajectories[tname] = tuple(seq)
    f.reject_unknown()
    env = Environment(
        name=name, source=str(path), origin=origin, area_enu_m=area, cruise_alt_m=cruise_alt,
        obstacle_margin_m=margin, vertical_clearance_m=clearance, base=base,
        buildings=tuple(buildings), waypoints=tuple(waypoints), trajectories=trajectories,
    )
    inside = env.blocked_points(np.array([s.enu_m for s in [base, *waypoints]]))
    if inside.any():
        k = int(np.flatnonzero(inside)[0])
        field = "base" if k == 0 else f"waypoints[{k - 1}]"
        raise f.error(field, "lies inside an inflated obstacle", ids[k])
    return env
