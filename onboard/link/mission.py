"""The vehicle's mission as the health monitor needs it: one position and dwell per item.

Pure. Items are numbered as the vehicle numbers them (so MISSION_CURRENT indexes them directly):
with ArduPilot, seq 0 is home and stays in as a zero-length item. An item without a position of
its own (DO_*, a take-off or landing with no coordinates) sits where the one before it ends; RTL
ends at home on the ground. Leg budgets come from LEG_BUDGETS when the GCS sent them for this
very mission (same CRC32), else from the performance model in calm air. Leg k runs from item
k-1 (home for k = 0), except the leg the vehicle resumes on: a replanned mission is flown from
where the vehicle hovered, so that leg starts there (``resume_from_enu_m``), not at home.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from missions.commands import MavCmd, MavFrame
from missions.items import Flavour, ItemRow, row_to_item, rows_crc32
from missions.performance import FlightCondition, PerformanceParams, hover_power_w, segment_resources
from onboard.estimators.auxiliary import LegBudget, MissionItemPlan
from onboard.telemetry import Home

_AMSL = frozenset({MavFrame.GLOBAL, MavFrame.GLOBAL_INT})
_RELATIVE = frozenset({MavFrame.GLOBAL_RELATIVE_ALT, MavFrame.GLOBAL_RELATIVE_ALT_INT,
                       MavFrame.GLOBAL_TERRAIN_ALT, MavFrame.GLOBAL_TERRAIN_ALT_INT})
_DWELL_IN_PARAM1 = frozenset({MavCmd.NAV_WAYPOINT, MavCmd.NAV_LOITER_TIME})
_ON_GROUND = frozenset({MavCmd.NAV_LAND})


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleMission:
    """Rows as downloaded, their CRC32, and the monitor's view of them."""

    rows: tuple[ItemRow, ...]
    crc32: int
    items: tuple[MissionItemPlan, ...]
    launch_enu_m: tuple[float, float, float]
    budgets: tuple[LegBudget, ...]
    budgets_from_gcs: bool
    resume_seq: int = 0  # the leg that starts at resume_from_enu_m (when that is given)
    resume_from_enu_m: tuple[float, float, float] | None = None

    @property
    def count(self) -> int:
        return len(self.rows)


def item_plans(rows: Sequence[ItemRow], home: Home) -> tuple[MissionItemPlan, ...]:
    here = (0.0, 0.0, 0.0)
    out = []
    for row in sorted(rows, key=lambda r: r.seq):
        item = row_to_item(row)
        command = int(row.command)
        if command == MavCmd.NAV_RETURN_TO_LAUNCH:
            here = (0.0, 0.0, 0.0)
        elif row.frame in _AMSL | _RELATIVE and command < 100:
            up = item.z - home.alt_amsl_m if row.frame in _AMSL else item.z
            if command in _ON_GROUND or not math.isfinite(up):
                up = 0.0 if command in _ON_GROUND else here[2]
            if row.x == 0 and row.y == 0:
                here = (here[0], here[1], float(up))
            else:
                here = home.to_enu(item.x, item.y, float(up))
        dwell = float(item.param1) if command in _DWELL_IN_PARAM1 else 0.0
        # A landing (or RTL) is flown at altitude to its point, then straight down.
        lands = command in _ON_GROUND or command == MavCmd.NAV_RETURN_TO_LAUNCH
        out.append(MissionItemPlan(position_enu_m=here,
                                   dwell_s=dwell if math.isfinite(dwell) and dwell > 0 else 0.0,
                                   lands=lands))
    return tuple(out)


def model_budgets(items: Sequence[MissionItemPlan], launch_enu_m: tuple[float, float, float],
                  params: PerformanceParams, *, resume_seq: int = 0,
                  resume_from_enu_m: tuple[float, float, float] | None = None
                  ) -> tuple[LegBudget, ...]:
    """Leg k: from item k-1 (the launch point for k = 0) to item k, plus the dwell there; leg
    ``resume_seq`` from ``resume_from_enu_m`` instead, when given. A landing leg is costed as
    the auxiliary estimator flies it: the transit at the start's altitude, then the descent."""
    calm = FlightCondition()
    ends = np.array([i.position_enu_m for i in items], dtype=np.float64)
    starts = np.vstack([np.asarray(launch_enu_m, dtype=np.float64)[None, :], ends[:-1]])
    if resume_from_enu_m is not None and 0 <= resume_seq < len(items):
        starts[resume_seq] = np.asarray(resume_from_enu_m, dtype=np.float64)
    lands = np.array([i.lands for i in items], dtype=bool)
    turn = np.where(lands[:, None], np.column_stack([ends[:, :2], starts[:, 2]]), ends)
    _, time_a, energy_a = segment_resources(starts, turn, params, calm)
    _, time_b, energy_b = segment_resources(turn, ends, params, calm)
    time_s, energy_wh = time_a + time_b, energy_a + energy_b
    hover_w = hover_power_w(params, calm)
    return tuple(LegBudget(time_s=float(t + i.dwell_s),
                           energy_wh=float(e + hover_w * i.dwell_s / 3600.0))
                 for t, e, i in zip(time_s, energy_wh, items))


def vehicle_mission(rows: Sequence[ItemRow], home: Home, params: PerformanceParams, *,
                    flavour: Flavour | str, gcs_budgets: tuple[LegBudget, ...] | None = None, resume_seq: int = 0,
                    resume_from_enu_m: tuple[float, float, float] | None = None
                    ) -> VehicleMission:
    """The mission as downloaded; ``resume_from_enu_m``: where leg ``resume_seq`` starts (the
    hover point of a replan, the vehicle's position on a restart), home when None. The CRC32 is
    of what an autopilot of ``flavour`` keeps (``missions.items.rows_crc32``)."""
    rows = tuple(sorted(rows, key=lambda r: r.seq))
    items = item_plans(rows, home)
    launch = (0.0, 0.0, 0.0)
    use_gcs = gcs_budgets is not None and len(gcs_budgets) == len(items)
    budgets = gcs_budgets if use_gcs and gcs_budgets is not None else (
        model_budgets(items, launch, params, resume_seq=resume_seq,
                      resume_from_enu_m=resume_from_enu_m) if items else ())
    return VehicleMission(rows=rows, crc32=rows_crc32(rows, flavour), items=items,
                          launch_enu_m=launch, budgets=budgets, budgets_from_gcs=use_gcs,
                          resume_seq=resume_seq, resume_from_enu_m=resume_from_enu_m)
