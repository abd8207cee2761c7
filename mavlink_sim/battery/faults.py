"""Pack faults, applied at an onset the caller chooses; each returns a new state.

- ``SeriesCellLoss``: one series element (a whole parallel group) fails short and is bypassed.
  The pack then has ``S - 1`` groups in series, so its voltage drops by one group's and it
  carries ``S / (S - 1)`` times the current for the same power; the bypassed group's charge is
  lost to the flight, which shortens the time to cut-off by roughly ``1 / S``. Its cell voltage
  reads 0 V from then on.
- ``ParallelCellLoss``: one cell of a group disconnects (a tab or fuse opens). The group keeps
  its voltage but loses that cell's charge and conductance, so the remaining cells share the
  group's current and that group empties first.
- ``ParasiticLoad``: an extra constant current drawn from the pack (a shorted servo, a stuck
  heater). ``sensed=False`` puts it upstream of the current sensor: the measured current and
  the coulomb count then miss it while the true charge still drains. A later ``ParasiticLoad``
  replaces the earlier one (``current_a=0`` clears it).
- ``ChargeLoss``: every cell loses ``fraction`` of its capacity in charge at once, at an
  unchanged current and wiring: the voltage steps down to a lower state of charge. No pack
  does this by itself; it is what ArduPilot SITL's battery does when ``SIM_BATT_VOLTAGE`` is
  changed in flight (it re-bases its state of charge on the new voltage), so the agent can be
  tried against that injection here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mavlink_sim.battery.pack import PackState, Wiring, evolve

MAX_PARASITIC_A = 50.0


@dataclass(frozen=True, slots=True, kw_only=True)
class SeriesCellLoss:
    group: int  # which series element fails, 0-based


@dataclass(frozen=True, slots=True, kw_only=True)
class ParallelCellLoss:
    group: int
    cell: int  # which cell of that group disconnects, 0-based


@dataclass(frozen=True, slots=True, kw_only=True)
class ParasiticLoad:
    current_a: float
    sensed: bool

    def __post_init__(self) -> None:
        if not (math.isfinite(self.current_a) and 0.0 <= self.current_a <= MAX_PARASITIC_A):
            raise ValueError(
                f"ParasiticLoad.current_a must be in 0..{MAX_PARASITIC_A} A, got {self.current_a!r}"
            )


@dataclass(frozen=True, slots=True, kw_only=True)
class ChargeLoss:
    fraction: float  # of each cell's capacity

    def __post_init__(self) -> None:
        if not (math.isfinite(self.fraction) and 0.0 < self.fraction < 1.0):
            raise ValueError(f"ChargeLoss.fraction must be in (0, 1), got {self.fraction!r}")


Fault = SeriesCellLoss | ParallelCellLoss | ParasiticLoad | ChargeLoss


def apply_fault(state: PackState, fault: Fault) -> PackState:
    """``state`` with ``fault`` in effect from now on."""
    if isinstance(fault, ParasiticLoad):
        return evolve(state, parasitic_a=fault.current_a, parasitic_sensed=fault.sensed)
    if isinstance(fault, ChargeLoss):
        return _lose_charge(state, fault.fraction)
    series, parallel = state.spec.series_cells, state.spec.parallel_cells
    if not 0 <= fault.group < series:
        raise ValueError(f"fault group must be in 0..{series - 1}, got {fault.group!r}")
    connected = list(state.wiring.connected)
    bypassed = list(state.wiring.bypassed)
    if isinstance(fault, SeriesCellLoss):
        if bypassed[fault.group]:
            raise ValueError(f"series group {fault.group} is already bypassed")
        bypassed[fault.group] = True
    else:
        if not 0 <= fault.cell < parallel:
            raise ValueError(f"fault cell must be in 0..{parallel - 1}, got {fault.cell!r}")
        k = fault.group * parallel + fault.cell
        if not connected[k]:
            raise ValueError(f"cell {fault.cell} of group {fault.group} is already disconnected")
        connected[k] = False
    wiring = Wiring(parallel_cells=parallel, connected=tuple(connected), bypassed=tuple(bypassed))
    groups = _group_voltages(state, wiring)
    return evolve(state, wiring=wiring, cell_voltages_v=groups, voltage_v=sum(groups))


def _group_voltages(state: PackState, wiring: Wiring) -> tuple[float, ...]:
    p = state.spec.parallel_cells
    out = []
    for g, count in enumerate(wiring.live_count):
        cells = range(g * p, (g + 1) * p)
        total = sum(state.cell_terminal_v[k] for k in cells if wiring.live_f[k])
        out.append(total / count if count else 0.0)
    return tuple(out)


def _lose_charge(state: PackState, fraction: float) -> PackState:
    b = state.bank
    qb = tuple(max(q - fraction * b.capacity_c[k], 0.0) for k, q in enumerate(state.qb_c))
    soc = tuple(b.soc(k, q) for k, q in enumerate(qb))
    cb = tuple(b.bulk_capacitance_f(k, s) for k, s in enumerate(soc))
    terminal = tuple(q / c - vcp - vcs for q, c, vcp, vcs
                     in zip(qb, cb, state.vcp_v, state.vcs_v, strict=True))
    changed = evolve(state, qb_c=qb, cell_soc=soc, cell_cb_f=cb, cell_terminal_v=terminal)
    groups = _group_voltages(changed, state.wiring)
    return evolve(changed, cell_voltages_v=groups, voltage_v=sum(groups))
