"""Flight plans over the environment: the route a trajectory flies, its legs' expected resources,
and the original trajectory T as path points 5-40 m apart (the paper's section 3.2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from missions.environment import Environment
from missions.errors import MissionsError
from missions.geometry import point_segment_distance
from missions.graph import LegResources, Paths, build_paths, leg_resources
from missions.performance import FlightCondition, PerformanceParams, dwell_resources
from missions.scenario import Scenario

MAX_SPACING_M = 40.0
MIN_SPACING_M = 5.0
MAX_PATH_POINTS = 1_000_000


@dataclass(frozen=True, slots=True, kw_only=True)
class Leg:
    """One leg of a route: travel from one node to the next, then the dwell there."""

    from_id: str
    to_id: str
    distance_m: float
    time_s: float
    energy_wh: float


@dataclass(frozen=True, slots=True, kw_only=True)
class RouteEstimate:
    legs: tuple[Leg, ...]

    @property
    def distance_m(self) -> float:
        return sum(leg.distance_m for leg in self.legs)

    @property
    def time_s(self) -> float:
        return sum(leg.time_s for leg in self.legs)

    @property
    def energy_wh(self) -> float:
        return sum(leg.energy_wh for leg in self.legs)


@dataclass(frozen=True, slots=True, kw_only=True)
class NodeSet:
    """Nodes of a resource graph: ids, ENU positions, and the obstacle-free paths between them."""

    ids: tuple[str, ...]
    positions_enu_m: NDArray[np.float64]
    paths: Paths

    def index(self, node_id: str) -> int:
        return self.ids.index(node_id)


def environment_nodes(env: Environment, *, extra: dict[str, NDArray[np.float64]] | None = None,
                      exclude: frozenset[str] = frozenset()) -> NodeSet:
    """Base, every waypoint not excluded, and extra named points (e.g. a hover point)."""
    ids = [env.base.id]
    pos = [env.base.enu_m]
    for w in env.waypoints:
        if w.id not in exclude:
            ids.append(w.id)
            pos.append(w.enu_m)
    for name, p in (extra or {}).items():
        ids.append(name)
        pos.append(np.asarray(p, dtype=np.float64))
    positions = np.array(pos, dtype=np.float64)
    return NodeSet(ids=tuple(ids), positions_enu_m=positions,
                   paths=build_paths(env, tuple(ids), positions))


def dwell_by_node(env: Environment, nodes: NodeSet, default_s: float) -> NDArray[np.float64]:
    """The dwell at each node (0 at base and at points that are not waypoints)."""
    known = set(env.waypoint_ids())
    return np.array([env.dwell_s(i, default_s) if i in known else 0.0 for i in nodes.ids])


def arc_resources(nodes: NodeSet, params: PerformanceParams, condition: FlightCondition,
                  *, dwell_s: NDArray[np.float64]) -> LegResources:
    """Directed n x n resources of travel i->j plus the dwell at j (``dwell_s`` per node)."""
    legs = leg_resources(nodes.paths, params, condition)
    _, _, hold_wh_per_s = dwell_resources(1.0, params, condition)
    off_diag = 1.0 - np.eye(len(nodes.ids))
    dwell = np.asarray(dwell_s, dtype=np.float64)
    return LegResources(
        distance_m=legs.distance_m,
        time_s=legs.time_s + off_diag * dwell[None, :],
        energy_wh=legs.energy_wh + off_diag * dwell[None, :] * hold_wh_per_s,
    )


def route_estimate(nodes: NodeSet, route_ids: list[str], arcs: LegResources) -> RouteEstimate:
    idx = [nodes.index(i) for i in route_ids]
    legs = tuple(
        Leg(from_id=route_ids[k], to_id=route_ids[k + 1],
            distance_m=float(arcs.distance_m[a, b]), time_s=float(arcs.time_s[a, b]),
            energy_wh=float(arcs.energy_wh[a, b]))
        for k, (a, b) in enumerate(zip(idx, idx[1:]))
    )
    return RouteEstimate(legs=legs)


def route_polyline(nodes: NodeSet, route_ids: list[str]) -> NDArray[np.float64]:
    """The obstacle-free polyline flying a route, bends included (no repeated joints)."""
    idx = [nodes.index(i) for i in route_ids]
    parts = [nodes.paths.path(a, b) for a, b in zip(idx, idx[1:])]
    if not parts:
        return nodes.positions_enu_m[idx[:1]]
    return np.concatenate([parts[0]] + [p[1:] for p in parts[1:]])


def resample_path(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Path points at most 40 m apart along straights; bends kept unless closer than 5 m.

    Refuses (MissionsError) a path that would need more than MAX_PATH_POINTS: the loader's
    bounds keep real paths far below it, and a path of 1e12 m must not be resampled point by point.
    """
    total_m = float(np.sum(np.linalg.norm(np.diff(points[:, :2], axis=0), axis=1)))
    if not np.isfinite(total_m) or total_m / MAX_SPACING_M > MAX_PATH_POINTS:
        raise MissionsError(f"a path of {total_m:.6g} m would need more than {MAX_PATH_POINTS} "
                            f"points {MAX_SPACING_M:g} m apart")
    out = [points[0]]
    for p in points[1:]:
        seg = p - out[-1]
        length = float(np.linalg.norm(seg[:2]))
        if length < MIN_SPACING_M:
            continue
        pieces = int(np.ceil(length / MAX_SPACING_M))
        for k in range(1, pieces + 1):
            out.append(out[-1] + seg / pieces if k == 1 else out[-1] + seg / pieces)
    if np.linalg.norm(out[-1][:2] - points[-1][:2]) > 1e-9:
        out.append(points[-1])
    return np.array(out)


@dataclass(frozen=True, slots=True, kw_only=True)
class TrajectoryIndex:
    """Distance of points to T and the arc length of their projection on T (the ordering rule)."""

    path_points_enu_m: NDArray[np.float64]

    def _segments(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        pts = self.path_points_enu_m[:, :2]
        a, b = pts[:-1], pts[1:]
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(b - a, axis=1))])
        return a, b, cum

    def distance_m(self, points_enu_m: NDArray[np.float64]) -> NDArray[np.float64]:
        a, b, _ = self._segments()
        return point_segment_distance(np.asarray(points_enu_m)[:, :2], a, b).min(axis=1)

    def arc_position_m(self, points_enu_m: NDArray[np.float64]) -> NDArray[np.float64]:
        a, b, cum = self._segments()
        p = np.asarray(points_enu_m)[:, :2]
        d = point_segment_distance(p, a, b)
        k = d.argmin(axis=1)
        ab = b[k] - a[k]
        ab2 = np.einsum("ij,ij->i", ab, ab)
        t = np.clip(np.einsum("ij,ij->i", p - a[k], ab) / np.where(ab2 > 0, ab2, 1.0), 0, 1)
        return cum[k] + t * np.sqrt(ab2)


def original_route_ids(scenario: Scenario) -> list[str]:
    base = scenario.environment.base.id
    return [base, *scenario.waypoint_ids, base]


def original_nodes(scenario: Scenario) -> NodeSet:
    """Base and the original mission's waypoints only: their paths are the same as among all the
    environment's nodes, at a fraction of the cost on a large environment."""
    keep = set(scenario.waypoint_ids)
    return environment_nodes(scenario.environment, exclude=frozenset(
        w for w in scenario.environment.waypoint_ids() if w not in keep))


def mission_estimate(scenario: Scenario, params: PerformanceParams | None = None) -> RouteEstimate:
    """Expected per-leg resources of the scenario's original mission (planner's estimate)."""
    params = params or scenario.vehicle.planner_params
    nodes = original_nodes(scenario)
    arcs = arc_resources(nodes, params, scenario.wind.condition(params),
                         dwell_s=dwell_by_node(scenario.environment, nodes,
                                               scenario.replanning.dwell_s))
    return route_estimate(nodes, original_route_ids(scenario), arcs)
