"""What the GCS knows about each vehicle, keyed by sysid, fed by the link watchdog.

Plain state with time as an argument: the watchdog writes, the other services and the console
read.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from missions.items import Flavour
from missions.mavlink.modes import MAV_AUTOPILOT_ARDUPILOTMEGA

MAV_AUTOPILOT_INVALID = 8
MAV_TYPE_GCS = 6


@dataclass(slots=True, kw_only=True)
class Telemetry:
    lat_deg: float | None = None
    lon_deg: float | None = None
    alt_rel_m: float | None = None
    voltage_v: float | None = None
    current_a: float | None = None
    mode: int | None = None
    armed: bool = False
    mission_seq: int | None = None


@dataclass(slots=True, kw_only=True)
class Vehicle:
    system_id: int
    autopilot_component: int
    autopilot: int
    vehicle_type: int
    link: str
    first_seen_s: float
    last_heartbeat_s: float
    components: dict[int, float] = field(default_factory=dict)  # compid -> last heartbeat
    telemetry: Telemetry = field(default_factory=Telemetry)
    lost: bool = False

    @property
    def flavour(self) -> Flavour:
        return Flavour.ARDUPILOT if self.autopilot == MAV_AUTOPILOT_ARDUPILOTMEGA else Flavour.PX4


class VehicleRegistry:
    def __init__(self, *, timeout_s: float = 3.0) -> None:
        self.timeout_s = timeout_s
        self._vehicles: dict[int, Vehicle] = {}

    def get(self, system_id: int) -> Vehicle | None:
        return self._vehicles.get(system_id)

    def all(self) -> list[Vehicle]:
        return [self._vehicles[k] for k in sorted(self._vehicles)]

    def on_heartbeat(self, *, system_id: int, component_id: int, autopilot: int,
                     vehicle_type: int, base_mode: int, custom_mode: int, link: str,
                     now_s: float) -> Vehicle | None:
        """Record a heartbeat; returns the vehicle if this one is its autopilot's and new."""
        if vehicle_type == MAV_TYPE_GCS:
            return None
        v = self._vehicles.get(system_id)
        is_autopilot = autopilot != MAV_AUTOPILOT_INVALID
        if v is None:
            if not is_autopilot:
                return None  # a companion (the agent) alone does not make a vehicle
            v = Vehicle(system_id=system_id, autopilot_component=component_id,
                        autopilot=autopilot, vehicle_type=vehicle_type, link=link,
                        first_seen_s=now_s, last_heartbeat_s=now_s)
            self._vehicles[system_id] = v
            v.components[component_id] = now_s
            self._set_mode(v, base_mode, custom_mode)
            return v
        v.components[component_id] = now_s
        if is_autopilot:
            v.autopilot_component, v.autopilot, v.vehicle_type = component_id, autopilot, vehicle_type
            v.last_heartbeat_s, v.link, v.lost = now_s, link, False
            self._set_mode(v, base_mode, custom_mode)
        return None

    @staticmethod
    def _set_mode(v: Vehicle, base_mode: int, custom_mode: int) -> None:
        v.telemetry.mode = custom_mode
        v.telemetry.armed = bool(base_mode & 128)  # MAV_MODE_FLAG_SAFETY_ARMED

    def alive(self, system_id: int, now_s: float) -> bool:
        v = self._vehicles.get(system_id)
        return v is not None and now_s - v.last_heartbeat_s <= self.timeout_s

    def newly_lost(self, now_s: float) -> list[Vehicle]:
        """Vehicles whose heartbeat has just timed out (each reported once per loss)."""
        out = []
        for v in self._vehicles.values():
            if not v.lost and now_s - v.last_heartbeat_s > self.timeout_s:
                v.lost = True
                out.append(v)
        return out
