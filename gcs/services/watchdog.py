"""Link watchdog: vehicles appear with their first heartbeat and are reported lost when it stops."""

from __future__ import annotations

import asyncio
import logging
from typing import Any

from gcs.link.dispatch import Dispatcher
from gcs.services.events import log_event
from gcs.services.vehicles import VehicleRegistry

log = logging.getLogger(__name__)


class Watchdog:
    def __init__(self, registry: VehicleRegistry, dispatcher: Dispatcher, *,
                 check_period_s: float = 0.5) -> None:
        self.registry = registry
        self.check_period_s = check_period_s
        self._loop: asyncio.AbstractEventLoop | None = None
        dispatcher.subscribe("HEARTBEAT", self._on_heartbeat)
        dispatcher.subscribe("GLOBAL_POSITION_INT", self._on_position)
        dispatcher.subscribe("SYS_STATUS", self._on_sys_status)
        dispatcher.subscribe("MISSION_CURRENT", self._on_mission_current)

    def _now(self) -> float:
        return (self._loop or asyncio.get_running_loop()).time()

    def _on_heartbeat(self, msg: Any, link: str) -> None:
        v = self.registry.on_heartbeat(
            system_id=msg.get_srcSystem(), component_id=msg.get_srcComponent(),
            autopilot=int(msg.autopilot), vehicle_type=int(msg.type),
            base_mode=int(msg.base_mode), custom_mode=int(msg.custom_mode), link=link,
            now_s=self._now())
        if v is not None:
            log_event(log, "vehicle_seen", sysid=v.system_id, compid=v.autopilot_component,
                      autopilot=v.autopilot, flavour=v.flavour.value, link=link)

    def _on_position(self, msg: Any, _link: str) -> None:
        v = self.registry.get(msg.get_srcSystem())
        if v is not None:
            t = v.telemetry
            t.lat_deg, t.lon_deg = msg.lat / 1e7, msg.lon / 1e7
            t.alt_rel_m = msg.relative_alt / 1000.0

    def _on_sys_status(self, msg: Any, _link: str) -> None:
        v = self.registry.get(msg.get_srcSystem())
        if v is not None:
            v.telemetry.voltage_v = msg.voltage_battery / 1000.0
            v.telemetry.current_a = None if msg.current_battery < 0 else msg.current_battery / 100.0

    def _on_mission_current(self, msg: Any, _link: str) -> None:
        v = self.registry.get(msg.get_srcSystem())
        if v is not None:
            v.telemetry.mission_seq = int(msg.seq)

    async def run(self) -> None:
        self._loop = asyncio.get_running_loop()
        while True:
            for v in self.registry.newly_lost(self._now()):
                log_event(log, "vehicle_lost", level=logging.WARNING, sysid=v.system_id,
                          silent_s=round(self._now() - v.last_heartbeat_s, 2))
            await asyncio.sleep(self.check_period_s)
