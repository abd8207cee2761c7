"""The live view of ``gcs serve`` on a terminal: vehicles, links, telemetry, replans.

Off a terminal the daemon only logs its structured ``event=...`` lines; this module is then not
used at all.
"""

from __future__ import annotations

import asyncio
import logging
import math
from collections.abc import Awaitable, Callable
from typing import TYPE_CHECKING

from rich.console import Console, Group
from rich.live import Live
from rich.logging import RichHandler
from rich.table import Table

from missions.mavlink.identity import AGENT_COMPONENT_ID

if TYPE_CHECKING:
    from gcs.daemon import GcsDaemon

REFRESH_S = 0.5


def log_handler(console: Console) -> logging.Handler:
    """Log lines printed above the live view instead of through it."""
    return RichHandler(console=console, show_path=False, markup=False, rich_tracebacks=True)


def _num(value: float | None, fmt: str) -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else format(value, fmt)


def render(daemon: GcsDaemon, now_s: float) -> Group:
    vehicles = Table(title="vehicles", expand=True)
    for col in ("sysid", "flavour", "link", "heartbeat", "armed", "mode", "lat", "lon",
                "alt m", "V", "seq", "mission"):
        vehicles.add_column(col)
    for v in daemon.registry.all():
        t = v.telemetry
        age = now_s - v.last_heartbeat_s
        beat = f"[red]lost {age:.0f}s[/red]" if v.lost else f"{age:.1f}s ago"
        rec = daemon.listener.store.get(v.system_id)
        mission = "-" if rec is None else f"{rec.kind} {rec.item_count} items {rec.crc32:08x}"
        agent = " +agent" if AGENT_COMPONENT_ID in v.components else ""
        vehicles.add_row(str(v.system_id), v.flavour.value + agent, v.link, beat,
                         "yes" if t.armed else "no", _num(t.mode, "#010x"),
                         _num(t.lat_deg, ".6f"), _num(t.lon_deg, ".6f"), _num(t.alt_rel_m, ".1f"),
                         _num(t.voltage_v, ".2f"), _num(t.mission_seq, "d"), mission)
    links = Table(title="links")
    for col in ("link", "received", "sent"):
        links.add_column(col)
    for link in daemon.router.links:
        links.add_row(link.name, str(link.received), str(link.sent))
    rp = daemon.replanner
    replans = Table(title=f"replans (planning {rp.in_flight}, queued so far {rp.queued_total})",
                    expand=True)
    for col in ("sysid", "request", "state", "reason", "reward", "items", "latency s", "detail"):
        replans.add_column(col)
    for e in reversed(daemon.history.entries()):
        style = {"uploaded": "green", "refused": "red", "no_plan": "yellow"}.get(e.state, "")
        state = f"[{style}]{e.state}[/{style}]" if style else e.state
        replans.add_row(str(e.system_id), str(e.request_id), state,
                        "" if e.reason == "none" else e.reason, _num(e.reward, ".0f"),
                        str(e.item_count or ""), _num(e.latency_s, ".2f"), e.detail)
    return Group(vehicles, links, replans)


def live_view(console: Console) -> Callable[[GcsDaemon], Awaitable[None]]:
    """A view for ``GcsDaemon.run(*views)`` drawing on ``console``."""

    async def view(daemon: GcsDaemon) -> None:
        loop = asyncio.get_running_loop()
        with Live(render(daemon, loop.time()), console=console, auto_refresh=False) as live:
            while True:
                await asyncio.sleep(REFRESH_S)
                live.update(render(daemon, loop.time()), refresh=True)

    return view


def terminal_view() -> tuple[logging.Handler, Callable[[GcsDaemon], Awaitable[None]]]:
    """The log handler and the live view, sharing one terminal."""
    console = Console()
    return log_handler(console), live_view(console)
