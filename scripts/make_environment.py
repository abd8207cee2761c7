"""Generate the shipped environments: the urban default and its larger siblings.

Run once; the YAML is the data, committed. Kept so a layout can be regenerated or varied:
    .venv/bin/python scripts/make_environment.py [--layout urban|district|city] [--seed N]
The district and city layouts also write their scenario (missions/data/scenarios/<layout>.yaml).

The three layouts are the same kind of city (blocks of tall and low buildings on a street grid,
inspection sites between them with quick looks and longer surveys, a base in the north-west
corner) at 1x, 4x and 16x the area. Each environment carries loops of original waypoints that the
planner's still-air model flies in about 20 minutes.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from missions.environment import Building, Environment, Site
from missions.geo import GeodeticOrigin
from missions.geometry import inflate_convex, points_inside
from missions.performance import PLANNER_ESTIMATE, FlightCondition
from missions.trajectory import arc_resources, dwell_by_node, environment_nodes, route_estimate

CRUISE_ALT_M = 30.0
MARGIN_M = 5.0
ENVIRONMENTS = Path(__file__).resolve().parents[1] / "missions/data/environments"
SCENARIOS = ENVIRONMENTS.parent / "scenarios"
LIMIT_SHARE = 0.8  # the one-shot limits: this share of what the rest of the loop needs


@dataclass(frozen=True, slots=True, kw_only=True)
class Layout:
    name: str
    side: int  # the urban block grid repeated side x side times
    n_waypoints: int
    loop_length: int  # originals per trajectory
    quick_share: float
    quick_dwell_s: tuple[float, float]
    survey_dwell_s: tuple[float, float]
    seed: int
    file: str
    scenario: dict | None = None  # the fault, wind and pack of the layout's scenario

    @property
    def area(self) -> tuple[float, float, float, float]:
        return (0.0, 280.0 * self.side, 0.0, 200.0 * self.side)

    @property
    def base(self) -> tuple[float, float]:
        return (16.0, 200.0 * self.side - 14.0)

    @property
    def centre(self) -> np.ndarray:
        return np.array([140.0 * self.side, 100.0 * self.side])


# Larger layouts hold shorter inspections (a survey grid's quick looks), so that a loop of 2x and
# 4x the originals still fits one ~20 minute battery.
LAYOUTS = {
    "urban": Layout(name="urban_default", side=1, n_waypoints=53, loop_length=12,
                    quick_share=0.4, quick_dwell_s=(10, 25), survey_dwell_s=(60, 150), seed=7,
                    file="urban.yaml"),
    "district": Layout(name="district", side=2, n_waypoints=200, loop_length=24,
                       quick_share=0.6, quick_dwell_s=(10, 25), survey_dwell_s=(30, 60), seed=11,
                       file="district.yaml", scenario={
                           "fault": {"type": "cell_loss", "onset_s": 300.0, "magnitude": 1,
                                     "arrangement": "series"},
                           "wind": {"force_n": 2.5, "from_deg": 250.0}, "past_flights": 65,
                           "description": "series cell loss at 300 s on a 24-waypoint loop "
                                          "among 200"}),
    "city": Layout(name="city", side=4, n_waypoints=800, loop_length=40,
                   quick_share=0.7, quick_dwell_s=(0, 5), survey_dwell_s=(10, 20), seed=13,
                   file="city.yaml", scenario={
                       "fault": {"type": "parasitic_load", "onset_s": 300.0, "magnitude": 8.0,
                                 "sensed": True},
                       "wind": {"force_n": 3.5, "from_deg": 90.0}, "past_flights": 80,
                       "description": "parasitic load (8 A, sensed) at 300 s on a 40-waypoint "
                                      "loop among 800"}),
}


def rectangle(cx: float, cy: float, w: float, h: float, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    corners = np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]])
    return corners @ np.array([[c, s], [-s, c]]) + [cx, cy]


def make_buildings(layout: Layout, rng: np.random.Generator) -> list[dict]:
    base = layout.base
    buildings: list[dict] = []
    for col in range(5 * layout.side):
        for row in range(4 * layout.side):
            cx = 36 + col * 52 + rng.uniform(-6, 6)
            cy = 28 + row * 48 + rng.uniform(-5, 5)
            if math.hypot(cx - base[0], cy - base[1]) < 40 or rng.random() < 0.12:
                continue
            w, h = rng.uniform(14, 30), rng.uniform(12, 24)
            poly = rectangle(cx, cy, w, h, rng.uniform(-0.35, 0.35))
            height = float(rng.choice([rng.uniform(8, 20), rng.uniform(32, 65)], p=[0.3, 0.7]))
            width = 2 if layout.side == 1 else 3
            buildings.append({"id": f"B{len(buildings) + 1:0{width}d}",
                              "height_m": round(height, 1),
                              "footprint_enu_m": [[round(float(x), 2), round(float(y), 2)]
                                                  for x, y in poly]})
    return buildings


def make_sites(layout: Layout, buildings: list[dict], rng: np.random.Generator
               ) -> list[tuple[float, float]]:
    area, base = layout.area, layout.base
    blocking = [inflate_convex(np.array(b["footprint_enu_m"]), MARGIN_M + 3.0)
                for b in buildings if b["height_m"] + 5.0 > CRUISE_ALT_M]
    pts: list[tuple[float, float]] = []
    while len(pts) < layout.n_waypoints:
        p = np.array([rng.uniform(area[0] + 8, area[1] - 8), rng.uniform(area[2] + 8, area[3] - 8)])
        if any(points_inside(p[None], poly)[0] for poly in blocking):
            continue
        if math.hypot(p[0] - base[0], p[1] - base[1]) < 22:
            continue
        if any(math.hypot(p[0] - q[0], p[1] - q[1]) < 15.0 for q in pts):
            continue
        pts.append((round(float(p[0]), 2), round(float(p[1]), 2)))
    # Number waypoints by angle around the centre so ids read naturally along a loop.
    centre = layout.centre
    pts.sort(key=lambda q: math.atan2(q[1] - centre[1], q[0] - centre[0]))
    return pts


def make(layout: Layout, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    buildings = make_buildings(layout, rng)
    pts = make_sites(layout, buildings, rng)
    # Inspection holds differ by site: a quick look at some, a longer survey at others, in 5 s
    # steps. Quick sites make the geometry of a replan matter, not only the count.
    dwells = [float(5 * round((rng.uniform(*layout.quick_dwell_s) if rng.random()
                               < layout.quick_share else rng.uniform(*layout.survey_dwell_s)) / 5))
              for _ in pts]
    width = 2 if layout.n_waypoints < 100 else 3
    waypoints = [{"id": f"W{i + 1:0{width}d}", "east_m": x, "north_m": y, "alt_m": CRUISE_ALT_M,
                  "dwell_s": d} for i, ((x, y), d) in enumerate(zip(pts, dwells))]
    area, base = layout.area, layout.base
    trajectories = pick_trajectories(layout, pts, waypoints, buildings)
    return {
        "kind": "environment",
        "name": layout.name,
        "origin": {"lat_deg": 47.397742, "lon_deg": 8.545594, "alt_amsl_m": 488.0},
        "area": {"east_min_m": area[0], "east_max_m": area[1],
                 "north_min_m": area[2], "north_max_m": area[3]},
        "cruise_alt_m": CRUISE_ALT_M,
        "obstacle_margin_m": MARGIN_M,
        "vertical_clearance_m": 5.0,
        "base": {"id": "BASE", "east_m": base[0], "north_m": base[1], "alt_m": 0.0},
        "buildings": buildings,
        "waypoints": waypoints,
        "trajectories": trajectories,
    }


def _loop(layout: Layout, pts: list[tuple[float, float]], rx: float, ry: float, phase: float,
          inner: float) -> list[int]:
    """The waypoints nearest a zig-zag between an outer and an inner ring, by angle."""
    centre, base, n = layout.centre, layout.base, layout.loop_length
    arr = np.array(pts)
    base_angle = math.atan2(base[1] - centre[1], base[0] - centre[0])
    chosen: list[int] = []
    for i in range(n):
        ang = base_angle + phase + 2 * math.pi * (i + 0.5) / n
        f = 1.0 if i % 2 == 0 else inner
        target = centre + [f * rx * math.cos(ang), f * ry * math.sin(ang)]
        order = np.argsort(np.linalg.norm(arr - target, axis=1))
        chosen.append(int(next(j for j in order if j not in chosen)))
    return chosen


def pick_trajectories(layout: Layout, pts: list[tuple[float, float]], waypoints: list[dict],
                      buildings: list[dict]) -> dict:
    """Three loops whose still-air flight time (planner's model, default dwell) is 19.6-21.4 min,
    so the scenarios' winds keep them inside the paper's 19-22 min."""
    area, base, s = layout.area, layout.base, layout.side
    sites = tuple(Site(id=w["id"], east_m=w["east_m"], north_m=w["north_m"], alt_m=w["alt_m"],
                       dwell_s=w["dwell_s"]) for w in waypoints)
    env = Environment(
        name="gen", source="gen", origin=GeodeticOrigin(lat_deg=0, lon_deg=0, alt_amsl_m=0),
        area_enu_m=area, cruise_alt_m=CRUISE_ALT_M, obstacle_margin_m=MARGIN_M,
        vertical_clearance_m=5.0, base=Site(id="BASE", east_m=base[0], north_m=base[1], alt_m=0.0),
        buildings=tuple(Building(id=b["id"], height_m=b["height_m"],
                                 footprint_enu_m=np.array(b["footprint_enu_m"]))
                        for b in buildings),
        waypoints=sites, trajectories={})
    nodes = environment_nodes(env)
    arcs = arc_resources(nodes, PLANNER_ESTIMATE, FlightCondition(),
                         dwell_s=dwell_by_node(env, nodes, 85.0))
    found: dict[str, list[str]] = {}
    seen: set[frozenset[int]] = set()
    overlap = int(layout.loop_length * 10 / 12)
    for rx, ry in ((118, 82), (110, 78), (122, 84), (100, 70), (90, 64), (80, 58), (70, 50)):
        for inner in (0.45, 0.35, 0.55, 0.6):
            for phase in np.linspace(-0.5, 0.5, 11):
                chosen = _loop(layout, pts, rx * s, ry * s, float(phase), inner)
                if frozenset(chosen) in seen:
                    continue
                ids = [waypoints[j]["id"] for j in chosen]
                minutes = route_estimate(nodes, ["BASE", *ids, "BASE"], arcs).time_s / 60
                if 19.6 <= minutes <= 21.4 and all(len(set(chosen) & q) < overlap for q in seen):
                    seen.add(frozenset(chosen))
                    found[f"loop_{'abc'[len(found)]}"] = ids
                if len(found) == 3:
                    return found
    raise SystemExit(f"only {len(found)} loops in 19.6-21.4 min: change the seed")


def make_scenario(layout: Layout, env_path: Path) -> str:
    """The layout's scenario: loop_a as listed, its fault, and a one-shot replan point at the
    first waypoint reached after the onset, with limits that make the optimum drop originals."""
    from missions.loader import load_environment
    from missions.scenario import Wind

    spec = layout.scenario or {}
    env = load_environment(env_path)
    loop = list(env.trajectories["loop_a"])
    nodes = environment_nodes(env)
    wind = Wind(force_n=spec["wind"]["force_n"], from_deg=spec["wind"]["from_deg"])
    arcs = arc_resources(nodes, PLANNER_ESTIMATE, wind.condition(PLANNER_ESTIMATE),
                         dwell_s=dwell_by_node(env, nodes, 85.0))
    legs = route_estimate(nodes, ["BASE", *loop, "BASE"], arcs).legs
    arrival = np.cumsum([leg.time_s for leg in legs])
    reached = int(np.searchsorted(arrival, spec["fault"]["onset_s"]))  # legs[reached] ends there
    hover = env.waypoint(loop[reached])
    rest = legs[reached + 1:]
    need = {"distance_m": sum(x.distance_m for x in rest), "time_s": sum(x.time_s for x in rest),
            "energy_wh": sum(x.energy_wh for x in rest)}
    limits = {"distance_m": round(2.0 * need["distance_m"], -2),
              "time_s": round(LIMIT_SHARE * need["time_s"]),
              "energy_wh": round(LIMIT_SHARE * need["energy_wh"], 1)}
    doc = {
        "kind": "scenario", "name": env_path.stem, "description": spec["description"],
        "environment": f"../environments/{env_path.name}",
        "vehicle": {"past_flights": spec["past_flights"],
                    "battery": {"series_cells": 4, "parallel_cells": 4, "cell_capacity_ah": 2.2,
                                "cell_cutoff_v": 2.5}},
        "trajectory": "loop_a", "direction": "as_listed", "wind": spec["wind"],
        "fault": spec["fault"],
        "replanning": {"cutoff_m": 25.0, "keep_originals_minus": 1, "dwell_s": 85.0},
        "replan_point": {"east_m": hover.east_m, "north_m": hover.north_m, "alt_m": hover.alt_m,
                         "next_index": reached + 1,
                         "elapsed_s": round(float(arrival[reached]) + 10.0),
                         "limits": limits},
    }
    described = spec["description"][0].upper() + spec["description"][1:]
    header = (f"# {described}:\n"
              f"# the {env_path.stem} layout of the same city at {layout.side ** 2}x the area. "
              f"Generated by\n# scripts/make_environment.py --layout {env_path.stem}; the "
              f"one-shot limits are {LIMIT_SHARE:.0%} of what\n# the rest of the loop needs "
              f"under the planner's model, so the optimum drops originals.\n")
    return header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layout", choices=sorted(LAYOUTS), default="urban")
    ap.add_argument("--seed", type=int, help="default: the layout's shipped seed")
    ap.add_argument("--out", type=Path, help="default: missions/data/environments/<layout>.yaml")
    args = ap.parse_args()
    layout = LAYOUTS[args.layout]
    seed = layout.seed if args.seed is None else args.seed
    out = args.out or ENVIRONMENTS / layout.file
    doc = make(layout, seed)
    area = layout.area
    square_m = (area[1] - area[0]) * (area[3] - area[2])
    header = (f"# The {args.layout} environment: {area[1]:.0f} m x {area[3]:.0f} m "
              f"({square_m:,.0f} m^2), local ENU metres from the\n"
              f"# origin. Generated by scripts/make_environment.py --layout {args.layout} "
              f"--seed {seed}; edit freely.\n")
    out.write_text(header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    print(f"wrote {out}: {len(doc['buildings'])} buildings, {len(doc['waypoints'])} waypoints, "
          f"trajectories {', '.join(doc['trajectories'])}")
    if layout.scenario is not None and args.out is None:
        scenario = SCENARIOS / layout.file
        scenario.write_text(make_scenario(layout, out))
        print(f"wrote {scenario}")


if __name__ == "__main__":
    main()
