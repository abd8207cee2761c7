"""The GCS heartbeat: vehicles (and PX4's GCS-link failsafe) see us at a steady 1 Hz."""

from __future__ import annotations

import asyncio

from gcs.link.messages import gcs_heartbeat_msg
from gcs.link.router import Router


async def send_heartbeats(router: Router, *, period_s: float = 1.0) -> None:
    loop = asyncio.get_running_loop()
    next_at = loop.time()
    while True:
        router.broadcast(gcs_heartbeat_msg())
        # Scheduled from the previous slot, not from now, so the period does not drift.
        next_at += period_s
        await asyncio.sleep(max(next_at - loop.time(), 0.0))
