"""The agent's rich status view on a terminal (the only onboard module besides cli.py with rich)."""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable

from rich.console import Console, Group
from rich.live import Live
from rich.table import Table

from onboard.agent import AgentView

REFRESH_S = 0.5


def _num(value: float, fmt: str = ".0f") -> str:
    return format(value, fmt) if math.isfinite(value) else "-"


def render(view: AgentView) -> Group:
    top = Table(title="onboard agent", show_header=False, expand=False)
    top.add_column("", style="bold")
    top.add_column("")
    top.add_row("vehicle time", f"{_num(view.vehicle_s, '.1f')} s")
    top.add_row("mode / phase", f"{view.mode} / {view.phase.value}")
    top.add_row("mission", f"{view.mission_items} items, crc32 {view.mission_crc32:08x}, "
                           f"budgets from {'GCS' if view.budgets_from_gcs else 'model'}")
    top.add_row("current seq", str(view.mission_seq))
    s = view.sample
    if s is not None:
        cells = " ".join(f"{v:.2f}" for v in s.cell_voltages_v)
        top.add_row("battery", f"{s.voltage_v:.2f} V ({cells}), {s.current_a:.1f} A")
    top.add_row("faults", ", ".join(view.faults) or "none")
    top.add_row("replans", f"{view.replans} (request {view.request_id})")
    top.add_row("last decision", view.last_decision or "-")
    parts: list[Table] = [top]
    h = view.health
    if h is not None:
        est = Table(title="estimates", show_header=True)
        for col in ("", "time s", "energy Wh"):
            est.add_column(col)
        est.add_row("battery (mean)", _num(h.battery_time_s), _num(h.battery_energy_wh, ".1f"))
        est.add_row("battery (low)", _num(h.battery_time_low_s),
                    _num(h.battery_energy_wh - h.battery_energy_std_wh, ".1f"))
        est.add_row("rest of mission", _num(h.need_time_s), _num(h.need_energy_wh, ".1f"))
        est.add_row("straight home", _num(h.home_time_s), _num(h.home_energy_wh, ".1f"))
        parts.append(est)
    return Group(*parts)


async def live_view(view: Callable[[], AgentView], console: Console) -> None:
    """Redraw until cancelled."""
    with Live(render(view()), console=console, refresh_per_second=4, transient=False) as live:
        while True:
            await asyncio.sleep(REFRESH_S)
            live.update(render(view()))
