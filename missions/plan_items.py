"""The plan-to-items rule: what a plan becomes on the vehicle.

Each planned waypoint is a NAV_WAYPOINT with its dwell in param1; the bends of the obstacle-free
path between them become NAV_WAYPOINTs with no dwell, so the vehicle flies what the planner
costed; the last item lands at base (NAV_LAND at base, or RTL when base is home). Altitudes are
relative to home (MAV_FRAME_GLOBAL_RELATIVE_ALT); the environment's origin is its home.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from missions.commands import MavCmd, MavFrame
from missions.environment import Environment
from missions.mission import GeoPoint, Mission, MissionItem
from missions.scenario import Scenario
from missions.trajectory import NodeSet, original_nodes, original_route_ids

ACCEPTANCE_RADIUS_M = 2.0


@dataclass(frozen=True, slots=True, kw_only=True)
class PlannedItems:
    """The mission plus, per item, the plan waypoint it belongs to (None for bends and landing)."""

    mission: Mission
    waypoint_of_item: tuple[str | None, ...]


def home_of(env: Environment) -> GeoPoint:
    lat, lon, alt = env.to_geodetic(env.base.enu_m)
    return GeoPoint(lat_deg=float(lat), lon_deg=float(lon), alt_amsl_m=float(alt))


def plan_to_mission(
    *, env: Environment, nodes: NodeSet, route_ids: list[str], default_dwell_s: float,
    takeoff: bool = False, land_with_rtl: bool = False,
) -> PlannedItems:
    """Items flying ``route_ids`` (first id = where the vehicle is, last id = base).

    ``takeoff`` starts with NAV_TAKEOFF at the first waypoint's altitude (pre-departure missions).
    Without it (a replan) the first item is the start itself: HOLD brakes a few metres past the
    point the vehicle reported, and the line from there to the plan's first bend was never
    checked against the obstacles; flying back to the start first keeps the vehicle on what the
    planner costed (and gives each hover point its own mission CRC).
    """
    if len(route_ids) < 2 or route_ids[-1] != env.base.id:
        raise ValueError(f"a plan must start somewhere and end at base, got {route_ids}")
    items: list[MissionItem] = []
    owners: list[str | None] = []
    home = home_of(env)

    def add_position(enu: np.ndarray, hold_s: float, owner: str | None) -> None:
        lat, lon, _ = env.to_geodetic(enu)
        items.append(MissionItem(
            command=MavCmd.NAV_WAYPOINT, frame=MavFrame.GLOBAL_RELATIVE_ALT,
            param1=hold_s, param2=ACCEPTANCE_RADIUS_M, param3=0.0, param4=math.nan,
            x=float(lat), y=float(lon), z=float(enu[2]),
        ))
        owners.append(owner)

    if takeoff:
        first_alt = float(nodes.positions_enu_m[nodes.index(route_ids[1])][2])
        items.append(MissionItem(command=MavCmd.NAV_TAKEOFF, frame=MavFrame.GLOBAL_RELATIVE_ALT,
                                 param4=math.nan, x=home.lat_deg, y=home.lon_deg, z=first_alt))
        owners.append(None)
    else:
        add_position(nodes.positions_enu_m[nodes.index(route_ids[0])], 0.0, None)
    for k, (a, b) in enumerate(zip(route_ids, route_ids[1:])):
        path = nodes.paths.path(nodes.index(a), nodes.index(b))
        last_leg = k == len(route_ids) - 2
        for bend in path[1:-1]:
            add_position(bend, 0.0, None)
        if not last_leg:
            add_position(path[-1], env.dwell_s(b, default_dwell_s), b)
    if land_with_rtl:
        items.append(MissionItem(command=MavCmd.NAV_RETURN_TO_LAUNCH, frame=MavFrame.MISSION))
    else:
        items.append(MissionItem(command=MavCmd.NAV_LAND, frame=MavFrame.GLOBAL_RELATIVE_ALT,
                                 param4=math.nan, x=home.lat_deg, y=home.lon_deg, z=0.0))
    owners.append(None)
    return PlannedItems(mission=Mission(items=tuple(items), home=home),
                        waypoint_of_item=tuple(owners))


def original_mission(scenario: Scenario) -> PlannedItems:
    """The scenario's original mission: take off, the trajectory's waypoints with their dwell
    and the bends between, land at base (what `gcs upload` and the simulator's --autostart
    load)."""
    return plan_to_mission(env=scenario.environment, nodes=original_nodes(scenario),
                           route_ids=original_route_ids(scenario),
                           default_dwell_s=scenario.replanning.dwell_s, takeoff=True)
