"""The pre-departure mission and its per-leg budgets (step 1 of docs/architecture.md). Pure.

Leg k ends at row seq k: the flight from the row before (from the launch point, base on the
ground, for k = 0) plus the dwell at row k, costed with the planner's performance model in the
scenario's wind, the same model ``missions.trajectory.mission_estimate`` sums per waypoint.
Rows without a position (RTL, DO_*) have 0 and leave the reference position where it was.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from missions.commands import MavCmd, MavFrame
from missions.environment import Environment
from missions.errors import MissionFormatError
from missions.formats import PlanDocument, problems, read_file
from missions.geo import geodetic_to_enu
from missions.items import Flavour, ItemRow, mission_to_rows, row_to_item
from missions.loader import OUTSIDE_AREA_M
from missions.performance import dwell_resources, segment_resources
from missions.plan_items import PlannedItems, home_of
from missions.scenario import Scenario

MATCH_RADIUS_M = 1.5  # a mission-file item this close to a waypoint is that waypoint
_AMSL = frozenset({MavFrame.GLOBAL, MavFrame.GLOBAL_INT})
_RELATIVE = frozenset({MavFrame.GLOBAL_RELATIVE_ALT, MavFrame.GLOBAL_RELATIVE_ALT_INT})
_DWELL_IN_PARAM1 = frozenset({MavCmd.NAV_WAYPOINT, MavCmd.NAV_LOITER_TIME})
_POSITIONAL = frozenset({MavCmd.NAV_WAYPOINT, MavCmd.NAV_TAKEOFF, MavCmd.NAV_LAND,
                         MavCmd.NAV_LOITER_TIME, MavCmd.NAV_LOITER_UNLIM,
                         MavCmd.NAV_LOITER_TURNS})


@dataclass(frozen=True, slots=True, kw_only=True)
class Prepared:
    """Rows to upload, the waypoint each row belongs to, and the legs' budgets."""

    rows: tuple[ItemRow, ...]
    waypoint_of_row: tuple[str | None, ...]
    leg_time_s: tuple[float, ...]
    leg_energy_wh: tuple[float, ...]


def _home_alt_amsl_m(env: Environment) -> float:
    return float(env.to_geodetic(env.base.enu_m)[2])


def row_position_enu_m(row: ItemRow, env: Environment) -> np.ndarray | None:
    if row.command not in _POSITIONAL or row.frame not in _AMSL | _RELATIVE:
        return None
    item = row_to_item(row)
    alt = item.z if row.frame in _AMSL else _home_alt_amsl_m(env) + item.z
    return np.asarray(geodetic_to_enu(env.origin, np.array([item.x, item.y, alt])))


def mission_from_file(path: Path | str, env: Environment) -> PlannedItems:
    """A mission file's items; each NAV_WAYPOINT on an environment waypoint is that waypoint.

    The file's problems (missions.formats.check) are refused, and so is an item more than
    OUTSIDE_AREA_M outside the environment's area: budgets are costed in that environment.
    """
    doc = read_file(path)
    found = problems(doc, file=str(path))
    if found:
        raise found[0]
    rows = mission_to_rows(doc.mission, Flavour.PX4)
    _refuse_far_rows(rows, env, file=str(path), doc=doc)
    owners: list[str | None] = []
    for row in rows:
        pos = row_position_enu_m(row, env) if row.command == MavCmd.NAV_WAYPOINT else None
        owner = None
        if pos is not None:
            for w in env.waypoints:
                if np.linalg.norm(w.enu_m - pos) <= MATCH_RADIUS_M:
                    owner = w.id
                    break
        owners.append(owner)
    # ArduPilot's seq 0 needs a home; a PX4-style file has none, and the base is where it starts.
    mission = doc.mission if doc.mission.home is not None else dataclasses.replace(
        doc.mission, home=home_of(env))
    return PlannedItems(mission=mission, waypoint_of_item=tuple(owners))


def _refuse_far_rows(rows: list[ItemRow], env: Environment, *, file: str, doc: PlanDocument
                     ) -> None:
    e0, e1, n0, n1 = env.area_enu_m
    m = OUTSIDE_AREA_M
    for k, row in enumerate(rows):
        pos = row_position_enu_m(row, env)
        if pos is not None and not (e0 - m <= pos[0] <= e1 + m and n0 - m <= pos[1] <= n1 + m):
            raise MissionFormatError(
                file=file, line=doc.line_of(k), field=f"items[{k}]",
                problem=f"lies more than {m:g} m outside the environment's area "
                        f"(east {e0:g}..{e1:g} m, north {n0:g}..{n1:g} m)",
                value=[round(float(pos[0]), 1), round(float(pos[1]), 1)])


def leg_budgets(rows: tuple[ItemRow, ...] | list[ItemRow], scenario: Scenario
                ) -> tuple[tuple[float, ...], tuple[float, ...]]:
    env = scenario.environment
    params = scenario.vehicle.planner_params
    condition = scenario.wind.condition(params)
    here = np.asarray(env.base.enu_m, dtype=np.float64)
    times, energies = [], []
    for row in rows:
        pos = row_position_enu_m(row, env)
        t = e = 0.0
        if pos is not None:
            _, ts, es = segment_resources(here, pos, params, condition)
            t, e = float(ts), float(es)
            here = pos
            if row.command in _DWELL_IN_PARAM1 and row.param1 > 0:
                _, dt, de = dwell_resources(float(row.param1), params, condition)
                t, e = t + dt, e + de
        times.append(t)
        energies.append(e)
    return tuple(times), tuple(energies)


def prepare(planned: PlannedItems, scenario: Scenario, flavour: Flavour) -> Prepared:
    rows = tuple(mission_to_rows(planned.mission, flavour))
    owners = planned.waypoint_of_item
    if flavour is Flavour.ARDUPILOT:
        owners = (None, *owners)
    times, energies = leg_budgets(rows, scenario)
    return Prepared(rows=rows, waypoint_of_row=tuple(owners), leg_time_s=times,
                    leg_energy_wh=energies)
