"""A series/parallel pack of individually simulated cells: its spec, its state, a new pack.

``series_cells`` groups in series, each of ``parallel_cells`` cells in parallel. Every cell has
its own aged parameters and its own state, so spread and faults act on real cells. The pack's
terminal voltage is the sum of the active groups' voltages; within a group the cells share one
terminal voltage and the current splits so that they keep sharing it (see ``step``).

Per-cell values are flat row-major tuples: cell ``p`` of group ``g`` is entry
``g * parallel_cells + p``. Fault bookkeeping lives in ``Wiring``: which cells are connected
(a parallel cell loss clears one) and which groups are bypassed (a series cell loss sets one).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mavlink_sim.battery.aging import AgingParams, cell_factors
from mavlink_sim.battery.cell import KELVIN_OFFSET, CellBank, CellParams, Floats, make_bank

_SECONDS_PER_HOUR = 3600.0


@dataclass(frozen=True, slots=True, kw_only=True)
class PackSpec:
    """Layout and cell chemistry of a pack; the default 4S3P holds about 95 Wh when new."""

    series_cells: int = 4
    parallel_cells: int = 3
    cell: CellParams = field(default_factory=CellParams)
    aging: AgingParams = field(default_factory=AgingParams)

    def __post_init__(self) -> None:
        if not 1 <= self.series_cells <= 14:
            raise ValueError(f"series_cells must be in 1..14, got {self.series_cells!r}")
        if not 1 <= self.parallel_cells <= 8:
            raise ValueError(f"parallel_cells must be in 1..8, got {self.parallel_cells!r}")

    @property
    def cell_count(self) -> int:
        return self.series_cells * self.parallel_cells


@dataclass(frozen=True, slots=True, kw_only=True)
class Wiring:
    """Which cells carry current, with the derived masks ``step`` needs."""

    parallel_cells: int
    connected: tuple[bool, ...]  # one per cell
    bypassed: tuple[bool, ...]  # one per series group
    live_f: Floats = field(init=False)  # 1.0 where a cell is in the circuit
    live_count: tuple[int, ...] = field(init=False)  # cells in the circuit, per group

    def __post_init__(self) -> None:
        connected = tuple(bool(c) for c in self.connected)
        bypassed = tuple(bool(b) for b in self.bypassed)
        p = self.parallel_cells
        if p < 1 or len(connected) != p * len(bypassed) or not bypassed:
            raise ValueError("Wiring needs parallel_cells entries of connected per group")
        groups = [connected[g * p : (g + 1) * p] for g in range(len(bypassed))]
        if not all(any(group) for group in groups):
            raise ValueError("every series group needs at least one connected cell")
        if all(bypassed):
            raise ValueError("at least one series group must stay in the circuit")
        live = tuple(
            1.0 if c and not bypassed[k // p] else 0.0 for k, c in enumerate(connected)
        )
        object.__setattr__(self, "connected", connected)
        object.__setattr__(self, "bypassed", bypassed)
        object.__setattr__(self, "live_f", live)
        counts = tuple(int(sum(live[g * p : (g + 1) * p])) for g in range(len(groups)))
        object.__setattr__(self, "live_count", counts)


@dataclass(frozen=True, slots=True, kw_only=True)
class PackState:
    """The pack at one instant; per-cell tuples are flat and row-major over (S, P)."""

    spec: PackSpec
    bank: CellBank
    wiring: Wiring
    time_s: float
    qb_c: Floats  # bulk charge of each cell
    vcp_v: Floats  # voltage across each cell's Rcp || Ccp pair
    vcs_v: Floats  # voltage across each cell's Rs || Cs pair
    temp_k: Floats
    cell_soc: Floats  # progpy's soc of each cell (kept so step need not recompute it)
    cell_cb_f: Floats  # each cell's bulk capacitance Cb(soc), kept for the same reason
    cell_terminal_v: Floats
    cell_voltages_v: Floats  # per series group; a bypassed group reads 0 V (it is shorted)
    parasitic_a: float = 0.0
    parasitic_sensed: bool = True
    voltage_v: float
    current_a: float = 0.0  # true pack current, parasitic included
    measured_current_a: float = 0.0  # what the pack's current sensor reports
    power_w: float = 0.0  # load power delivered in the last step (parasitic excluded)
    energy_drawn_wh: float = 0.0  # all energy out of the pack, parasitic included
    charge_drawn_ah: float = 0.0
    measured_charge_drawn_ah: float = 0.0  # the coulomb count an autopilot would keep
    at_cutoff: bool = False  # latched: once a cell fell below cut-off under load

    def __post_init__(self) -> None:
        n = self.spec.cell_count
        if len(self.bank.capacity_c) != n or len(self.wiring.connected) != n:
            raise ValueError(f"PackState bank and wiring must cover {n} cells")
        for name in (
            "qb_c", "vcp_v", "vcs_v", "temp_k", "cell_soc", "cell_cb_f", "cell_terminal_v",
        ):
            values = tuple(float(v) for v in getattr(self, name))
            if len(values) != n:
                raise ValueError(f"PackState.{name} must have {n} entries, got {len(values)}")
            object.__setattr__(self, name, values)
        groups = tuple(float(v) for v in self.cell_voltages_v)
        if len(groups) != self.spec.series_cells:
            raise ValueError("PackState.cell_voltages_v needs one entry per series group")
        object.__setattr__(self, "cell_voltages_v", groups)

    @property
    def connected(self) -> tuple[bool, ...]:
        return self.wiring.connected

    @property
    def bypassed(self) -> tuple[bool, ...]:
        return self.wiring.bypassed

    @property
    def active_series(self) -> int:
        return self.spec.series_cells - sum(self.wiring.bypassed)

    @property
    def group_capacity_ah(self) -> Floats:
        """Usable charge (full to soc 0) of each group's connected cells; 0 if bypassed."""
        return tuple(0.0 if bypassed else cap for cap, bypassed in zip(
            self._group_sum(self.bank.capacity_c), self.wiring.bypassed, strict=True
        ))

    @property
    def capacity_ah(self) -> float:
        """The pack's usable charge: its weakest active group's."""
        return min(c for c, b in zip(self.group_capacity_ah, self.wiring.bypassed, strict=True)
                   if not b)

    @property
    def soc(self) -> float:
        """True state of charge, 0..1: the charge left in the emptiest active group."""
        left = self._group_sum(tuple(
            c * s for c, s in zip(self.bank.capacity_c, self.cell_soc, strict=True)
        ))
        total = self._group_sum(self.bank.capacity_c)
        group_soc = [
            lft / tot for lft, tot, b in zip(left, total, self.wiring.bypassed, strict=True)
            if not b
        ]
        return min(max(min(group_soc), 0.0), 1.0)

    @property
    def temperature_c(self) -> float:
        """The hottest connected cell."""
        hottest = max(t for t, c in zip(self.temp_k, self.wiring.connected, strict=True) if c)
        return hottest - KELVIN_OFFSET

    @property
    def min_cell_v(self) -> float:
        """The lowest terminal voltage of any cell in the circuit."""
        return min(v for v, live in zip(self.cell_terminal_v, self.wiring.live_f, strict=True)
                   if live)

    def cell_grid(self, name: str) -> np.ndarray:
        """A per-cell tuple such as ``"cell_terminal_v"`` as a (series, parallel) array."""
        return np.array(getattr(self, name)).reshape(
            self.spec.series_cells, self.spec.parallel_cells
        )

    def _group_sum(self, values: Floats) -> Floats:
        """Per group, the sum of ``values`` over its connected cells (charges become Ah)."""
        p = self.spec.parallel_cells
        masked = [v if c else 0.0 for v, c in zip(values, self.wiring.connected, strict=True)]
        scale = 1.0 / _SECONDS_PER_HOUR
        return tuple(
            sum(masked[g * p : (g + 1) * p]) * scale for g in range(self.spec.series_cells)
        )


def new_pack(
    spec: PackSpec,
    *,
    past_flights: int,
    rng: np.random.Generator,
    initial_soc: float = 1.0,
) -> PackState:
    """A rested pack aged by ``past_flights``, charged to ``initial_soc``; same rng, same pack."""
    if not 0.0 < initial_soc <= 1.0:
        raise ValueError(f"initial_soc must be in (0, 1], got {initial_soc!r}")
    capacity, resistance = cell_factors(
        spec.aging,
        past_flights=past_flights,
        shape=(spec.series_cells, spec.parallel_cells),
        rng=rng,
    )
    bank = make_bank(
        spec.cell, capacity_factor=capacity.ravel(), resistance_factor=resistance.ravel()
    )
    n = spec.cell_count
    qb = tuple(bank.charge_at_soc_c(k, initial_soc) for k in range(n))
    soc = tuple(bank.soc(k, qb[k]) for k in range(n))
    cb = tuple(bank.bulk_capacitance_f(k, soc[k]) for k in range(n))
    terminal = tuple(q / c for q, c in zip(qb, cb, strict=True))
    p = spec.parallel_cells
    groups = tuple(sum(terminal[g * p : (g + 1) * p]) / p for g in range(spec.series_cells))
    return PackState(
        spec=spec,
        bank=bank,
        wiring=Wiring(
            parallel_cells=p, connected=(True,) * n, bypassed=(False,) * spec.series_cells
        ),
        time_s=0.0,
        qb_c=qb,
        vcp_v=(0.0,) * n,
        vcs_v=(0.0,) * n,
        temp_k=(spec.cell.ambient_k,) * n,
        cell_soc=soc,
        cell_cb_f=cb,
        cell_terminal_v=terminal,
        cell_voltages_v=groups,
        voltage_v=sum(groups),
    )


_FIELDS = tuple(f.name for f in dataclasses.fields(PackState))


def evolve(state: PackState, **changes: Any) -> PackState:
    """``dataclasses.replace`` without the validation, for values this package has just built.

    ``step`` runs thousands of times a flight, and re-validating a dozen tuples each time would
    cost it a third of its time; what it passes is already tuples of floats of the right length.
    """
    new = object.__new__(PackState)
    for name in _FIELDS:
        object.__setattr__(new, name, changes[name] if name in changes else getattr(state, name))
    return new
