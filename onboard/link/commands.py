"""The agent's commands to its autopilot: ``missions.mavlink.command_client`` on the link.

One command of each number at a time (a second waits for the first); COMMAND_ACKs are routed to
the exchange waiting for their command. Params that are not finite go out as 0. A command that
is refused, or never acknowledged, is a LinkError naming it.
"""

from __future__ import annotations

import asyncio
import logging
import math
from collections.abc import Callable
from typing import Any

from missions.mavlink.command_client import CommandClient, CommandTimeouts
from missions.mavlink.driver import drive
from onboard.link.connection import LinkError

__all__ = ["CommandSender", "CommandTimeouts"]

log = logging.getLogger(__name__)


class NoAck(LinkError):
    """Every attempt went unanswered: the command may or may not have been carried out."""


class CommandSender:
    """``await send(command, params)``; feed COMMAND_ACKs to ``on_ack``."""

    def __init__(self, *, send: Callable[[Any], None], target_system: int,
                 target_component: int, timeouts: CommandTimeouts = CommandTimeouts()) -> None:
        self._send = send
        self._target = (target_system, target_component)
        self._timeouts = timeouts
        self._waiting: dict[int, asyncio.Queue[Any]] = {}
        self._locks: dict[int, asyncio.Lock] = {}

    def on_ack(self, msg: Any) -> None:
        queue = self._waiting.get(int(msg.command))
        if queue is not None:
            queue.put_nowait(msg)

    async def send(self, command: int, params: tuple[float, ...]) -> None:
        """Until ACCEPTED; LinkError naming the result (or the silence) otherwise."""
        machine = CommandClient(command, [p if math.isfinite(p) else 0.0 for p in params],
                                target_system=self._target[0],
                                target_component=self._target[1], timeouts=self._timeouts)
        async with self._locks.setdefault(command, asyncio.Lock()):
            inbox: asyncio.Queue[Any] = asyncio.Queue()
            self._waiting[command] = inbox
            try:
                await drive(machine, inbox=inbox, send=self._sent)
            finally:
                self._waiting.pop(command, None)
        outcome = machine.result
        assert outcome is not None
        if outcome.result is None:
            log.info("event=command_retry command=%d attempt=%d", command, outcome.attempts)
            raise NoAck(f"command {command}: no COMMAND_ACK after {outcome.attempts} attempts")
        if not outcome.accepted:
            raise LinkError(f"command {command}: {outcome.result_name}")

    def _sent(self, msg: Any) -> None:
        if msg.confirmation > 0:  # the previous attempt went unanswered
            log.info("event=command_retry command=%d attempt=%d", msg.command, msg.confirmation)
        self._send(msg)
