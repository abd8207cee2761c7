"""Which replan requests are planned at all. Pure: the request and what the GCS knows in, a
refusal (reason and a sentence an operator can act on) or None out."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from gcs.link.messages import ReceivedRequest
from gcs.services.store import MissionRecord
from missions.environment import Environment
from missions.geo import geodetic_to_enu
from missions.mavlink.replan import FAULT_TYPES, ReplanReason
from missions.performance import PerformanceParams

# How far outside the environment's area a hover point may be before the request is impossible
# (the planner's graph only covers the area; a vehicle blown a little outside is still served).
AREA_SLACK_M = 200.0
MIN_SPEED_FACTOR, MAX_SPEED_FACTOR = 0.05, 1.0
MAX_ALT_REL_M = 500.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Refusal:
    reason: ReplanReason
    detail: str


def _bad(detail: str) -> Refusal:
    return Refusal(reason=ReplanReason.BAD_REQUEST, detail=detail)


def check_fields(req: ReceivedRequest, *, env: Environment, params: PerformanceParams) -> Refusal | None:
    """Malformed or physically impossible values."""
    for f in fields(req):
        value = getattr(req, f.name)
        if isinstance(value, float) and not math.isfinite(value):
            return _bad(f"{f.name} is not finite ({value!r})")
    if not (-90.0 <= req.lat_deg <= 90.0 and -180.0 <= req.lon_deg <= 180.0):
        return _bad(f"position ({req.lat_deg}, {req.lon_deg}) is not a latitude/longitude")
    for name in ("remaining_distance_m", "remaining_flight_time_s", "remaining_energy_wh",
                 "remaining_distance_std_m", "remaining_flight_time_std_s", "remaining_energy_std_wh",
                 "parasitic_power_w"):
        if getattr(req, name) < 0.0:
            return _bad(f"{name} is negative ({getattr(req, name)!r})")
    if req.fault_type not in FAULT_TYPES:
        return _bad(f"fault_type {req.fault_type} is not a UAV_REPLAN_FAULT_TYPE")
    if not MIN_SPEED_FACTOR <= req.speed_factor <= MAX_SPEED_FACTOR:
        return _bad(f"speed_factor {req.speed_factor!r} outside "
                    f"[{MIN_SPEED_FACTOR}, {MAX_SPEED_FACTOR}]")
    wind = math.hypot(req.wind_north_m_s, req.wind_east_m_s)
    if wind >= params.max_speed_m_s:
        return _bad(f"wind {wind:.1f} m/s is at or above the vehicle's top speed "
                    f"{params.max_speed_m_s} m/s: it cannot hold position")
    east, north, up = geodetic_to_enu(env.origin, np.array([req.lat_deg, req.lon_deg,
                                                            req.alt_amsl_m]))
    e0, e1, n0, n1 = env.area_enu_m
    if not (e0 - AREA_SLACK_M <= east <= e1 + AREA_SLACK_M
            and n0 - AREA_SLACK_M <= north <= n1 + AREA_SLACK_M):
        return _bad(f"hover point ({east:.0f} E, {north:.0f} N) m is more than {AREA_SLACK_M:.0f} m"
                    f" outside environment {env.name}")
    if not -10.0 <= up <= MAX_ALT_REL_M:
        return _bad(f"altitude {req.alt_amsl_m:.1f} m AMSL is {up:.1f} m from the origin's")
    return None


def check_mission(req: ReceivedRequest, record: MissionRecord | None, *,
                  scenario_name: str) -> Refusal | None:
    """The request must refer to a mission this GCS put on that vehicle."""
    if record is None:
        return Refusal(reason=ReplanReason.NO_MISSION,
                       detail=f"no mission uploaded by this GCS for vehicle {req.system_id}")
    if record.scenario != scenario_name:
        return Refusal(reason=ReplanReason.NO_MISSION,
                       detail=f"vehicle {req.system_id}'s mission is from scenario "
                              f"{record.scenario}, this GCS plans for {scenario_name}")
    if not 0 <= req.next_seq < record.item_count:
        return _bad(f"next_seq {req.next_seq} outside the uploaded mission's "
                    f"{record.item_count} items")
    return None
