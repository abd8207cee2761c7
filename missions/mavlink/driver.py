"""The loop that runs one protocol machine over a link, on the event loop's clock.

The machines (the mission-protocol clients of ``missions.mavlink.mission_client``, the
COMMAND_LONG exchange of ``missions.mavlink.command_client``) are pure: they say what to send when they
start, on each message and on each tick, and when they next need a tick (``next_deadline_s``:
their retransmission timeout, measured from the link's round trips by ``missions.mavlink.rtt``,
or a fixed ACK wait). ``drive`` is the rest, shared by the GCS and the agent: the caller routes
the messages meant for the machine into ``inbox`` and says how to ``send``; ``drive`` sends what
the machine answers, ticks it at its deadline (and at least every ``IDLE_WAKE_S``, so a steady
stream of messages never starves the timer) and returns once it is done. Its outcome is then the
machine's ``result``.
"""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable
from typing import Any, Protocol

from missions.mavlink.transfer import Failed, TransferResult, refusal_backoff_s

IDLE_WAKE_S = 0.05


class Machine(Protocol):
    """What ``drive`` needs of a machine (messages in and out are pymavlink messages)."""

    @property
    def done(self) -> bool: ...

    @property
    def next_deadline_s(self) -> float | None: ...

    def start(self, now_s: float) -> list[Any]: ...

    def on_message(self, msg: Any, now_s: float) -> list[Any]: ...

    def on_tick(self, now_s: float) -> list[Any]: ...


async def drive(machine: Machine, *, inbox: asyncio.Queue[Any],
                send: Callable[[Any], None]) -> None:
    """Run ``machine`` until it is done: what arrives in ``inbox`` in, what it answers to
    ``send``."""
    loop = asyncio.get_running_loop()
    for m in machine.start(loop.time()):
        send(m)
    while not machine.done:
        due = machine.next_deadline_s
        wait_s = IDLE_WAKE_S if due is None else min(max(due - loop.time(), 0.0), IDLE_WAKE_S)
        try:
            # asyncio.timeout, not wait_for: 3.11's wait_for can swallow a cancel that arrives
            # as the awaited item does, and the task then never stops.
            async with asyncio.timeout(wait_s):
                msg = await inbox.get()
        except TimeoutError:
            msg = None
        now_s = loop.time()
        out = [] if msg is None else machine.on_message(msg, now_s)
        for m in out + machine.on_tick(now_s):  # tick even while messages keep the inbox busy
            send(m)


async def paused_after_refusal(failure: Failed, refusals: int, *, give_up_at_s: float,
                               note: Callable[[Failed, float], None]) -> bool:
    """After the ``refusals``-th "not now" in a row (``Failed.refused_for_now``: the vehicle is
    busy with another client's transfer): ``note`` it, wait the back-off and say True; False
    when ``give_up_at_s`` (loop time) leaves no room for another attempt."""
    pause_s = refusal_backoff_s(refusals)
    if asyncio.get_running_loop().time() + pause_s >= give_up_at_s:
        return False
    note(failure, pause_s)
    await asyncio.sleep(pause_s)
    return True


async def asked_until_free(attempt: Callable[[], Awaitable[TransferResult | None]], *,
                           give_up_at_s: float,
                           note: Callable[[Failed, float], None]) -> TransferResult | None:
    """``attempt`` (one transfer), made again after each "not now" refusal until
    ``give_up_at_s``; its last result."""
    refusals = 0
    while True:
        result = await attempt()
        if not (isinstance(result, Failed) and result.refused_for_now):
            return result
        refusals += 1
        if not await paused_after_refusal(result, refusals, give_up_at_s=give_up_at_s,
                                          note=note):
            return result
