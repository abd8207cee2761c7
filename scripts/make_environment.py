"""Generate the default urban environment (missions/data/environments/urban.yaml).

Run once; the YAML is the data, committed. Kept so the layout can be regenerated or varied:
    .venv/bin/python scripts/make_environment.py [--seed 7]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import yaml

from missions.geometry import inflate_convex, points_inside

AREA = (0.0, 280.0, 0.0, 200.0)  # 56,000 m^2
BASE = (16.0, 186.0)
CRUISE_ALT_M = 30.0
MARGIN_M = 5.0
N_WAYPOINTS = 53
QUICK_SHARE = 0.4
_GEN_BUILDINGS: tuple = ()


def rectangle(cx: float, cy: float, w: float, h: float, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    corners = np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]])
    return corners @ np.array([[c, s], [-s, c]]) + [cx, cy]


def make(seed: int) -> dict:
    rng = np.random.default_rng(seed)
    buildings = []
    k = 0
    for col in range(5):
        for row in range(4):
            cx = 36 + col * 52 + rng.uniform(-6, 6)
            cy = 28 + row * 48 + rng.uniform(-5, 5)
            if math.hypot(cx - BASE[0], cy - BASE[1]) < 40 or rng.random() < 0.12:
                continue
            w, h = rng.uniform(14, 30), rng.uniform(12, 24)
            poly = rectangle(cx, cy, w, h, rng.uniform(-0.35, 0.35))
            k += 1
            height = float(rng.choice([rng.uniform(8, 20), rng.uniform(32, 65)], p=[0.3, 0.7]))
            buildings.append({"id": f"B{k:02d}", "height_m": round(height, 1),
                              "footprint_enu_m": [[round(float(x), 2), round(float(y), 2)]
                                                  for x, y in poly]})
    global _GEN_BUILDINGS
    from missions.environment import Building
    _GEN_BUILDINGS = tuple(Building(id=b["id"], height_m=b["height_m"],
                                    footprint_enu_m=np.array(b["footprint_enu_m"]))
                           for b in buildings)
    blocking = [inflate_convex(np.array(b["footprint_enu_m"]), MARGIN_M + 3.0)
                for b in buildings if b["height_m"] + 5.0 > CRUISE_ALT_M]
    pts: list[tuple[float, float]] = []
    while len(pts) < N_WAYPOINTS:
        p = np.array([rng.uniform(AREA[0] + 8, AREA[1] - 8), rng.uniform(AREA[2] + 8, AREA[3] - 8)])
        if any(points_inside(p[None], poly)[0] for poly in blocking):
            continue
        if math.hypot(p[0] - BASE[0], p[1] - BASE[1]) < 22:
            continue
        if any(math.hypot(p[0] - q[0], p[1] - q[1]) < 15.0 for q in pts):
            continue
        pts.append((round(float(p[0]), 2), round(float(p[1]), 2)))
    # Number waypoints by angle around the centre so ids read naturally along a loop.
    centre = np.array([140.0, 100.0])
    pts.sort(key=lambda q: math.atan2(q[1] - centre[1], q[0] - centre[0]))
    # Inspection holds differ by site: a quick look (10-25 s) at some, a long survey (60-150 s)
    # at others, in 5 s steps. Quick sites make the geometry of a replan matter, not only the count.
    dwells = [float(5 * round((rng.uniform(10, 25) if rng.random() < QUICK_SHARE
                               else rng.uniform(60, 150)) / 5)) for _ in pts]
    waypoints = [{"id": f"W{i + 1:02d}", "east_m": x, "north_m": y, "alt_m": CRUISE_ALT_M,
                  "dwell_s": d} for i, ((x, y), d) in enumerate(zip(pts, dwells))]
    trajectories = pick_trajectories(pts, waypoints)
    return {
        "kind": "environment",
        "name": "urban_default",
        "origin": {"lat_deg": 47.397742, "lon_deg": 8.545594, "alt_amsl_m": 488.0},
        "area": {"east_min_m": AREA[0], "east_max_m": AREA[1],
                 "north_min_m": AREA[2], "north_max_m": AREA[3]},
        "cruise_alt_m": CRUISE_ALT_M,
        "obstacle_margin_m": MARGIN_M,
        "vertical_clearance_m": 5.0,
        "base": {"id": "BASE", "east_m": BASE[0], "north_m": BASE[1], "alt_m": 0.0},
        "buildings": buildings,
        "waypoints": waypoints,
        "trajectories": trajectories,
    }


def _loop(pts: list[tuple[float, float]], rx: float, ry: float, phase: float, inner: float
          ) -> list[int]:
    """12 waypoints nearest a zig-zag between an outer and an inner ring, by angle."""
    centre = np.array([140.0, 100.0])
    arr = np.array(pts)
    base_angle = math.atan2(BASE[1] - centre[1], BASE[0] - centre[0])
    chosen: list[int] = []
    for i in range(12):
        ang = base_angle + phase + 2 * math.pi * (i + 0.5) / 12
        f = 1.0 if i % 2 == 0 else inner
        target = centre + [f * rx * math.cos(ang), f * ry * math.sin(ang)]
        order = np.argsort(np.linalg.norm(arr - target, axis=1))
        chosen.append(int(next(j for j in order if j not in chosen)))
    return chosen


def pick_trajectories(pts: list[tuple[float, float]], waypoints: list[dict]) -> dict:
    """Three loops whose still-air flight time (planner's model, default dwell) is 19.6-21.4 min,
    so the scenarios' winds keep them inside the paper's 19-22 min."""
    from missions.environment import Environment, Site
    from missions.geo import GeodeticOrigin
    from missions.performance import PLANNER_ESTIMATE, FlightCondition
    from missions.trajectory import arc_resources, dwell_by_node, environment_nodes, route_estimate

    sites = tuple(Site(id=w["id"], east_m=w["east_m"], north_m=w["north_m"], alt_m=w["alt_m"],
                       dwell_s=w["dwell_s"]) for w in waypoints)
    env = Environment(name="gen", source="gen", origin=GeodeticOrigin(lat_deg=0, lon_deg=0,
                      alt_amsl_m=0), area_enu_m=AREA, cruise_alt_m=CRUISE_ALT_M,
                      obstacle_margin_m=MARGIN_M, vertical_clearance_m=5.0,
                      base=Site(id="BASE", east_m=BASE[0], north_m=BASE[1], alt_m=0.0),
                      buildings=_GEN_BUILDINGS, waypoints=sites, trajectories={})
    nodes = environment_nodes(env)
    arcs = arc_resources(nodes, PLANNER_ESTIMATE, FlightCondition(),
                         dwell_s=dwell_by_node(env, nodes, 85.0))
    found: dict[str, list[str]] = {}
    seen: set[frozenset[int]] = set()
    for rx, ry in ((118, 82), (110, 78), (122, 84), (100, 70)):
        for inner in (0.45, 0.35, 0.55, 0.6):
            for phase in np.linspace(-0.5, 0.5, 11):
                chosen = _loop(pts, rx, ry, float(phase), inner)
                if frozenset(chosen) in seen:
                    continue
                ids = [waypoints[j]["id"] for j in chosen]
                minutes = route_estimate(nodes, ["BASE", *ids, "BASE"], arcs).time_s / 60
                if 19.6 <= minutes <= 21.4 and all(len(set(chosen) & s) < 10 for s in seen):
                    seen.add(frozenset(chosen))
                    found[f"loop_{'abc'[len(found)]}"] = ids
                if len(found) == 3:
                    return found
    raise SystemExit(f"only {len(found)} loops in 19.6-21.4 min: change the seed")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).resolve().parents[1] / "missions/data/environments/urban.yaml")
    args = ap.parse_args()
    doc = make(args.seed)
    header = ("# The default urban environment: 280 m x 200 m (56,000 m^2), local ENU metres from the\n"
              "# origin. Generated by scripts/make_environment.py --seed %d; edit freely.\n" % args.seed)
    args.out.write_text(header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    print(f"wrote {args.out}: {len(doc['buildings'])} buildings, {len(doc['waypoints'])} waypoints")


if __name__ == "__main__":
    main()
