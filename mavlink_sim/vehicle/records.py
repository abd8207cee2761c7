"""Frozen records the vehicle hands out: events, snapshots for telemetry, the flight outcome."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from enum import IntEnum, StrEnum


class FlightMode(StrEnum):
    HOLD = "hold"
    MISSION = "mission"
    TAKEOFF = "takeoff"
    RTL = "rtl"
    LAND = "land"


class Severity(IntEnum):
    """MAV_SEVERITY values, so the link can forward them as STATUSTEXT unchanged."""

    CRITICAL = 2
    WARNING = 4
    NOTICE = 5
    INFO = 6


@dataclass(frozen=True, slots=True, kw_only=True)
class Event:
    time_s: float
    kind: str  # armed, disarmed, takeoff, mode, reached, mission, current, fault, collision, ...
    text: str
    severity: Severity = Severity.INFO
    seq: int = -1  # the mission item concerned, if any


class Result(StrEnum):
    LANDED_AT_BASE = "landed_at_base"
    LANDED_ELSEWHERE = "landed_elsewhere"
    FAILED = "failed"
    NOT_FINISHED = "not_finished"  # still on the ground before take-off, or still flying


@dataclass(frozen=True, slots=True, kw_only=True)
class Outcome:
    result: Result
    reason: str
    time_s: float
    flight_time_s: float
    east_m: float
    north_m: float
    up_m: float
    lat_deg: float
    lon_deg: float
    distance_to_base_m: float
    soc: float
    voltage_v: float
    energy_drawn_wh: float
    flight_left_s: float  # hover endurance of the pack as it was at the end; 0 after a failure
    waypoints: tuple[str, ...]  # environment waypoints reached, in order
    items_reached: int
    fault_onset_s: float | None = None

    def as_json(self) -> dict[str, object]:
        out = asdict(self)
        out["result"] = str(self.result)
        out["waypoints"] = list(self.waypoints)
        return out


@dataclass(frozen=True, slots=True, kw_only=True)
class Snapshot:
    """The vehicle at one instant, as telemetry reports it (truth fields marked true_)."""

    time_s: float
    east_m: float
    north_m: float
    up_m: float
    local_north_m: float  # from home, as LOCAL_POSITION_NED reports it
    local_east_m: float
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    alt_rel_m: float
    v_east_m_s: float
    v_north_m_s: float
    v_up_m_s: float
    heading_deg: float
    roll_rad: float
    pitch_rad: float
    airspeed_m_s: float
    throttle_pct: int
    mode: FlightMode
    armed: bool
    landed: bool
    failed: bool
    voltage_v: float
    cell_voltages_v: tuple[float, ...]
    measured_current_a: float
    measured_charge_ah: float
    coulomb_remaining_pct: int
    temperature_c: float
    true_soc: float
    true_power_w: float
    mission_seq: int
    mission_count: int
    mission_finished: bool
    home_lat_deg: float
    home_lon_deg: float
    home_alt_amsl_m: float
