"""REPLAN_REQUEST and REPLAN_STATUS of our dialect (``uav_replan.xml``) as values, in SI units.

Pure: no pymavlink, so the agent's decision policy builds requests and reads statuses without
loading the dialect. The enum numbers are the dialect's (tests/missions/mavlink/test_replan.py
checks them against the generated module); field order and wire scaling live in
``missions.mavlink.replan_codec``, the only place that turns these values into messages and back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum


class ReplanFault(IntEnum):
    """UAV_REPLAN_FAULT_TYPE: what made the agent ask."""

    NONE = 0
    CELL_LOSS = 1
    PARASITIC_LOAD = 2
    SPEED_LOSS = 3
    RUL_SHORT = 4


class ReplanState(IntEnum):
    """UAV_REPLAN_STATE: where the GCS is with a request."""

    RECEIVED = 0
    PLANNING = 1
    UPLOADED = 2
    NO_PLAN = 3
    REFUSED = 4


class ReplanReason(IntEnum):
    """UAV_REPLAN_REASON: why a request got NO_PLAN or REFUSED."""

    NONE = 0
    INFEASIBLE = 1
    DEADLINE = 2
    UPLOAD_FAILED = 3
    BUSY = 4
    BAD_REQUEST = 5
    NO_MISSION = 6
    STALE_REQUEST = 7


FAULT_TYPES = frozenset(int(f) for f in ReplanFault)


@dataclass(frozen=True, slots=True, kw_only=True)
class ReplanRequest:
    """What a REPLAN_REQUEST says: the hover point, the next mission item, the agent's estimates
    of what the battery has left (mean and standard deviation), the fault and the flight
    condition.

    ``fault_type`` is a ``ReplanFault`` when the agent builds a request; a received one may
    carry any number (the GCS refuses one that is not a ``ReplanFault``).
    """

    request_id: int
    time_boot_ms: int
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    next_seq: int
    remaining_distance_m: float
    remaining_distance_std_m: float
    remaining_flight_time_s: float
    remaining_flight_time_std_s: float
    remaining_energy_wh: float
    remaining_energy_std_wh: float
    fault_type: int
    fault_magnitude: float
    wind_north_m_s: float
    wind_east_m_s: float
    speed_factor: float
    parasitic_power_w: float


@dataclass(frozen=True, slots=True, kw_only=True)
class ReplanStatus:
    """What a REPLAN_STATUS says about one request (``item_count`` and ``mission_crc32``
    describe the uploaded mission; ``reason`` is a ``ReplanReason`` number)."""

    request_id: int
    state: ReplanState
    item_count: int = 0
    mission_crc32: int = 0
    reward: float = math.nan
    reason: int = ReplanReason.NONE
