"""Pre-departure (step 1 of docs/architecture.md): the original mission onto the vehicle,
verified, and its leg budgets to the agent. Only ever run on an operator's explicit
``gcs upload``."""

from __future__ import annotations

import asyncio
import logging
import time
from dataclasses import dataclass
from typing import Any

from gcs.link.messages import leg_budget_msgs
from gcs.link.router import Router
from gcs.link.transfers import Target, VerifiedUpload, upload_verified
from gcs.services.events import log_event
from gcs.services.original import Prepared
from gcs.services.store import MissionRecord, MissionStore
from gcs.services.vehicles import VehicleRegistry
from missions.items import Flavour
from missions.mavlink.identity import AGENT_COMPONENT_ID

log = logging.getLogger(__name__)


class VehicleNotFound(RuntimeError):
    pass


@dataclass(frozen=True, slots=True, kw_only=True)
class PreflightResult:
    upload: VerifiedUpload
    legs: int
    legs_acked: bool


async def wait_for_vehicle(registry: VehicleRegistry, system_id: int, *, timeout_s: float,
                           poll_s: float = 0.05) -> None:
    loop = asyncio.get_running_loop()
    give_up = loop.time() + timeout_s
    while registry.get(system_id) is None:
        if loop.time() >= give_up:
            raise VehicleNotFound(f"no heartbeat from vehicle {system_id} within {timeout_s:g} s")
        await asyncio.sleep(poll_s)


async def send_leg_budgets(router: Router, *, system_id: int, crc32: int, prepared: Prepared,
                           margin_frac: float, ack_wait_s: float = 0.5,
                           attempts: int = 6) -> bool:
    """Send the chunks, then resend from whatever leg the agent's ACK says is missing."""
    loop = asyncio.get_running_loop()
    acks: asyncio.Queue[Any] = asyncio.Queue()
    total = len(prepared.leg_time_s)

    def take(msg: Any, _link: str) -> None:
        if msg.get_srcSystem() == system_id and msg.mission_crc32 == crc32:
            acks.put_nowait(msg)

    start = 0
    with router.dispatcher.subscribed(("LEG_BUDGETS_ACK",), take):
        for _ in range(attempts):
            for m in leg_budget_msgs(target_system=system_id, target_component=AGENT_COMPONENT_ID,
                                     crc32=crc32, time_s=prepared.leg_time_s,
                                     energy_wh=prepared.leg_energy_wh, margin_frac=margin_frac,
                                     start_leg=start):
                router.send_to(system_id, m)
            until = loop.time() + ack_wait_s
            while (left := until - loop.time()) > 0:
                try:
                    ack = await asyncio.wait_for(acks.get(), timeout=left)
                except TimeoutError:
                    break
                if int(ack.next_leg_index) >= total:
                    return True
                # Later chunks may still be on their way: resend only once the wait is over.
                start = max(start, int(ack.next_leg_index))
    return False


async def preflight(router: Router, *, registry: VehicleRegistry, store: MissionStore,
                    prepared: Prepared, scenario_name: str, system_id: int,
                    flavour: Flavour, target: Target, margin_frac: float) -> PreflightResult:
    done = await upload_verified(router, prepared.rows, target)
    store.put(MissionRecord(
        system_id=system_id, flavour=flavour, scenario=scenario_name, crc32=done.crc32,
        waypoint_of_row=prepared.waypoint_of_row, reached_before=(), kind="original",
        uploaded_unix_s=time.time()))
    log_event(log, "mission_uploaded", sysid=system_id, kind="original", items=len(done.rows),
              crc32=f"{done.crc32:08x}", attempts=done.attempts, upload_s=done.upload_s,
              readback_s=done.readback_s)
    acked = await send_leg_budgets(router, system_id=system_id, crc32=done.crc32,
                                   prepared=prepared, margin_frac=margin_frac)
    log_event(log, "leg_budgets", level=logging.INFO if acked else logging.WARNING,
              sysid=system_id, legs=len(prepared.leg_time_s), acked=acked)
    return PreflightResult(upload=done, legs=len(prepared.leg_time_s), legs_acked=acked)
