"""COMMAND_LONG with COMMAND_ACK wait and retry, on wall time.

Each attempt waits ``ack_timeout_s``; a retry repeats the command with ``confirmation`` counted
up, as the command protocol asks. IN_PROGRESS keeps the wait open; any other result than
ACCEPTED fails at once (a DENIED mode change does not improve by asking again).
"""

from __future__ import annotations

import asyncio
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from onboard.link.connection import LinkError

log = logging.getLogger(__name__)

MAV_RESULT_ACCEPTED = 0
MAV_RESULT_IN_PROGRESS = 5
_RESULT_NAMES = {0: "accepted", 1: "temporarily_rejected", 2: "denied", 3: "unsupported",
                 4: "failed", 5: "in_progress", 6: "cancelled"}


@dataclass(frozen=True, slots=True, kw_only=True)
class CommandTimeouts:
    ack_timeout_s: float = 0.5
    attempts: int = 3


class NoAck(LinkError):
    """Every attempt went unanswered: the command may or may not have been carried out."""


class CommandSender:
    """``await send(command, params)``; feed COMMAND_ACKs to ``on_ack``."""

    def __init__(self, *, mav: Callable[[], Any], send: Callable[[Any], None],
                 target_system: int, target_component: int,
                 timeouts: CommandTimeouts = CommandTimeouts()) -> None:
        self._mav = mav
        self._send = send
        self._target = (target_system, target_component)
        self._timeouts = timeouts
        self._waiting: dict[int, asyncio.Queue[int]] = {}
        self._locks: dict[int, asyncio.Lock] = {}

    def on_ack(self, msg: Any) -> None:
        if msg.get_srcSystem() != self._target[0]:
            return
        queue = self._waiting.get(int(msg.command))
        if queue is not None:
            queue.put_nowait(int(msg.result))

    async def send(self, command: int, params: tuple[float, ...]) -> None:
        """Until ACCEPTED; LinkError naming the result (or the silence) otherwise."""
        full = [0.0 if not math.isfinite(p) else float(p) for p in params]
        full += [0.0] * (7 - len(full))
        lock = self._locks.setdefault(command, asyncio.Lock())
        async with lock:
            queue: asyncio.Queue[int] = asyncio.Queue()
            self._waiting[command] = queue
            try:
                await self._exchange(command, full, queue)
            finally:
                self._waiting.pop(command, None)

    async def _exchange(self, command: int, params: list[float], queue: asyncio.Queue[int]) -> None:
        loop = asyncio.get_running_loop()
        for confirmation in range(self._timeouts.attempts):
            self._send(self._mav().command_long_encode(*self._target, command, confirmation,
                                                       *params))
            deadline = loop.time() + self._timeouts.ack_timeout_s
            while (left := deadline - loop.time()) > 0:
                try:
                    # asyncio.timeout, not wait_for: 3.11's wait_for can swallow a cancel that
                    # arrives as the awaited item does, and the task then never stops.
                    async with asyncio.timeout(left):
                        result = await queue.get()
                except TimeoutError:
                    break
                if result == MAV_RESULT_ACCEPTED:
                    return
                if result == MAV_RESULT_IN_PROGRESS:
                    deadline = loop.time() + self._timeouts.ack_timeout_s
                    continue
                raise LinkError(f"command {command}: {_RESULT_NAMES.get(result, result)}")
            log.info("event=command_retry command=%d attempt=%d", command, confirmation + 1)
        raise NoAck(f"command {command}: no COMMAND_ACK after "
                        f"{self._timeouts.attempts} attempts")
