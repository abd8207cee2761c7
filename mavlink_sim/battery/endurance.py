"""How much flight is left: simulate a copy of the pack forward at constant power to cut-off."""

from __future__ import annotations

import math
from dataclasses import dataclass

from mavlink_sim.battery.pack import PackState, evolve
from mavlink_sim.battery.step import step


@dataclass(frozen=True, slots=True, kw_only=True)
class Endurance:
    """Time and load energy from a state to cut-off at one constant power."""

    time_s: float
    energy_wh: float  # delivered to the load (a parasitic draw is not counted)
    reached_cutoff: bool  # False when ``max_time_s`` ran out first


def endurance(
    state: PackState,
    *,
    power_w: float,
    dt_s: float = 1.0,
    max_time_s: float = 4.0 * 3600.0,
) -> Endurance:
    """Seconds and Wh left until a cell hits cut-off at ``power_w``, starting from ``state``.

    The step is exact for the R-C pairs at any dt, so 1 s (the default) is accurate to a few
    tenths of a percent and costs ~25 ms for a 20-minute remainder; the crossing is interpolated
    within the last step. A state already at cut-off has nothing left.
    """
    if not (math.isfinite(power_w) and power_w > 0.0):
        raise ValueError(f"power_w must be a finite number > 0, got {power_w!r}")
    if not (math.isfinite(max_time_s) and max_time_s > 0.0):
        raise ValueError(f"max_time_s must be a finite number > 0, got {max_time_s!r}")
    if state.at_cutoff:
        return Endurance(time_s=0.0, energy_wh=0.0, reached_cutoff=True)
    cutoff_v = state.bank.cutoff_v
    current = evolve(state, time_s=0.0)
    previous_min_v = current.min_cell_v
    delivered_wh = 0.0
    hours = dt_s / 3600.0
    while current.time_s < max_time_s:
        ahead = step(current, power_w=power_w, dt_s=dt_s)
        if ahead.at_cutoff:
            drop = previous_min_v - ahead.min_cell_v
            fraction = (previous_min_v - cutoff_v) / drop if drop > 0.0 else 1.0
            fraction = min(max(fraction, 0.0), 1.0)
            return Endurance(
                time_s=current.time_s + fraction * dt_s,
                energy_wh=delivered_wh + fraction * ahead.power_w * hours,
                reached_cutoff=True,
            )
        delivered_wh += ahead.power_w * hours
        previous_min_v = ahead.min_cell_v
        current = ahead
    return Endurance(time_s=current.time_s, energy_wh=delivered_wh, reached_cutoff=False)
