"""Explicit operator actions before departure: arm and start the uploaded mission.

The GCS never changes flight mode while replanning; this is what the operator does by hand at
the start of a flight, so `gcs start` is a separate, explicit command. It runs on the GCS's
shared link (``gcs.link``: one connection, a dispatcher, a router) and sends its commands with
the shared command/ACK exchange (``missions.mavlink.command_client``): each waits 1 s for its
COMMAND_ACK, three attempts.
"""

from __future__ import annotations

import asyncio
import math
import time
from dataclasses import dataclass
from typing import Any

from gcs.link.connection import AUTOPILOT_COMPONENT_ID, MavLink
from gcs.link.dispatch import Dispatcher
from gcs.link.heartbeat import send_heartbeats
from gcs.link.router import Router
from missions.commands import MavCmd
from missions.mavlink.command_client import CommandClient, CommandTimeouts
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.signing import SigningKey

# Signing link id of `gcs start`: not 1, the first link of `gcs serve`, which runs beside it as
# the same 255/195. One signing stream per (link id, sysid, compid): two senders sharing one
# interleave their timestamps, and receivers refuse the older frames as replays.
OPERATOR_LINK_ID = 200
COMMANDS = CommandTimeouts(ack_timeout_s=1.0, attempts=3)


class OperatorError(RuntimeError):
    """The vehicle did not answer, or refused."""


@dataclass(frozen=True, slots=True, kw_only=True)
class StartResult:
    system_id: int
    armed_s: float
    started_s: float


async def _heard(router: Router, *, system_id: int, timeout_s: float) -> bool:
    """Whether the vehicle's autopilot sends a HEARTBEAT within ``timeout_s``."""
    heard = asyncio.Event()

    def on_heartbeat(msg: Any, _link: str) -> None:
        if (msg.get_srcSystem(), msg.get_srcComponent()) == (system_id, AUTOPILOT_COMPONENT_ID):
            heard.set()

    with router.dispatcher.subscribed(("HEARTBEAT",), on_heartbeat):
        try:
            async with asyncio.timeout(timeout_s):  # not wait_for (missions.mavlink.driver)
                await heard.wait()
        except TimeoutError:
            return False
    return True


async def _command(router: Router, *, system_id: int, command: MavCmd,
                   params: list[float]) -> None:
    machine = CommandClient(command, params, target_system=system_id,
                            target_component=AUTOPILOT_COMPONENT_ID, timeouts=COMMANDS)
    await router.drive(machine, system_id=system_id, message_types=("COMMAND_ACK",))
    outcome = machine.result
    assert outcome is not None
    if outcome.result is None:
        raise OperatorError(f"vehicle {system_id} did not acknowledge command {int(command)}")
    if not outcome.accepted:
        raise OperatorError(f"vehicle {system_id} refused command {int(command)}: "
                            f"result {outcome.result}")


async def _arm_and_start(router: Router, *, system_id: int, url: str, wait_s: float,
                         t0: float) -> StartResult:
    if not await _heard(router, system_id=system_id, timeout_s=t0 + wait_s - time.monotonic()):
        raise OperatorError(f"no heartbeat from vehicle {system_id} within {wait_s:g} s "
                            f"on {url}")
    nan = math.nan
    await _command(router, system_id=system_id, command=MavCmd.COMPONENT_ARM_DISARM,
                   params=[1.0, 0.0, nan, nan, nan, nan, nan])
    armed = time.monotonic() - t0
    await _command(router, system_id=system_id, command=MavCmd.MISSION_START,
                   params=[0.0, 0.0, nan, nan, nan, nan, nan])
    return StartResult(system_id=system_id, armed_s=armed, started_s=time.monotonic() - t0)


def arm_and_start(url: str, *, system_id: int = 1, wait_s: float = 10.0,
                  source_system: int = GCS_SYSTEM_ID,
                  source_component: int = GCS_COMPONENT_ID,
                  signing_key: SigningKey | None = None) -> StartResult:
    """Arm vehicle ``system_id`` and start its mission; raises OperatorError on refusal."""
    t0 = time.monotonic()
    dispatcher = Dispatcher()
    # Without a key too: the link warns that it runs unsigned.
    link = MavLink(url, dispatcher=dispatcher, source_system=source_system,
                   source_component=source_component, signing_key=signing_key,
                   link_id=OPERATOR_LINK_ID)
    router = Router([link], dispatcher)

    async def main() -> StartResult:
        tasks = [asyncio.create_task(link.run()), asyncio.create_task(send_heartbeats(router))]
        try:
            return await _arm_and_start(router, system_id=system_id, url=url, wait_s=wait_s,
                                        t0=t0)
        finally:
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)

    try:
        return asyncio.run(main())
    finally:
        router.close()
