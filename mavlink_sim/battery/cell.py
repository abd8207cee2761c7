"""One Li-ion cell: a float/numpy port of NASA progpy's ``BatteryCircuit`` equations.

The equivalent circuit (Daigle & Sankararaman, PHM 2013) has a bulk capacitor ``Cb`` whose
capacitance is a cubic in state of charge (that cubic *is* the open-circuit-voltage curve), a
surface R-C pair ``Rs || Cs``, a concentration-polarisation pair ``Rcp || Ccp`` whose resistance
grows exponentially as the cell empties, a self-discharge resistor ``Rp`` and a lumped thermal
mass. The terminal voltage is ``v = qb / Cb(soc) - vcp - vcs``; the load current enters only
through the derivatives.

We keep progpy's equations and default parameters (an 18650-class cell, 2.16 Ah usable) but
integrate differently: the R-C pairs are advanced with their exact exponential solution for a
current held over the step, so the step is stable at any dt (progpy's forward Euler needs
dt well below the ~1 s ``Rcp Ccp`` time constant). The bulk charge is exact for a constant
current. Temperature is forward Euler: its time constant is ~1600 s.

Per-cell values are flat tuples of floats, one entry per cell of a pack in row-major order
(cell ``p`` of series group ``g`` is entry ``g * parallel_cells + p``): for the dozen cells of a
4S3P pack a plain-float loop steps about twice as fast as numpy, whose per-call overhead
dominates at that size.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

KELVIN_OFFSET = 273.15
Floats = tuple[float, ...]


@dataclass(frozen=True, slots=True, kw_only=True)
class CellParams:
    """Nominal (new) cell parameters; the defaults are progpy ``BatteryCircuit``'s."""

    charge_max_c: float = 7856.3254  # qMax: charge on Cb when full
    capacity_c: float = 7777.0  # CMax: charge between full and soc 0
    # Cb(soc) = cb3_f soc^3 + cb2_f soc^2 + cb1_f soc + cb0_f (progpy Cbp0..Cbp3)
    cb3_f: float = -230.0
    cb2_f: float = 1.2
    cb1_f: float = 2079.9
    cb0_f: float = 27.055726
    rs_ohm: float = 0.0538926
    cs_f: float = 234.387
    rcp0_ohm: float = 0.0697776
    rcp1_ohm: float = 1.50528e-17
    rcp_exponent: float = 37.223  # Rcp = rcp0 + rcp1 exp(rcp_exponent (1 - soc))
    ccp_f: float = 14.8223
    rp_ohm: float = 1.0e4
    ambient_k: float = 292.1
    heat_capacity_j_k: float = 800.0
    ambient_transfer_w_k: float = 0.5
    hcp_gain: float = 19.0  # progpy's hcp: share of Rcp's heat that reaches the cell mass
    hcs_gain: float = 1.0  # progpy's hcs: same for Rs
    cutoff_v: float = 3.0

    def __post_init__(self) -> None:
        for name in (
            "charge_max_c", "capacity_c", "rs_ohm", "cs_f", "rcp0_ohm", "ccp_f", "rp_ohm",
            "ambient_k", "heat_capacity_j_k", "cutoff_v",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"CellParams.{name} must be positive, got {value!r}")
        if self.capacity_c > self.charge_max_c:
            raise ValueError("CellParams.capacity_c must not exceed charge_max_c")

    @property
    def capacity_ah(self) -> float:
        return self.capacity_c / 3600.0




@dataclass(frozen=True, slots=True, kw_only=True)
class CellBank:
    """Per-cell parameters after aging and spread (flat tuples, row-major over (S, P)).

    Aging scales charge (``charge_max_c``, ``capacity_c`` and the Cb cubic together, so the
    open-circuit voltage stays the same function of soc) and every resistance by the cell's
    ``resistance_factor``. The capacitors Cs and Ccp shrink by that same factor, which keeps
    the R-C time constants (the shape of the voltage response) those of the new cell: so a
    cell's ``Rcp`` is ``resistance_factor * rcp_nominal(soc)`` and its ``tau_cp`` is
    ``Ccp_new * rcp_nominal(soc)``, with ``rcp_nominal = rcp0 + rcp1 exp(rcp_exponent (1 - soc))``.
    """

    charge_max_c: Floats
    capacity_c: Floats
    cb3_f: Floats
    cb2_f: Floats
    cb1_f: Floats
    cb0_f: Floats
    rs_ohm: Floats
    resistance_factor: Floats
    tau_cs_s: float
    ccp_nominal_f: float
    rcp0_nominal_ohm: float
    rcp1_at_empty_ohm: float  # rcp1 exp(rcp_exponent): Rcp's growth term at soc 0
    rcp_exponent: float
    rp_ohm: float
    ambient_k: float
    heat_capacity_j_k: float
    ambient_transfer_w_k: float
    hcp_gain: float
    hcs_gain: float
    cutoff_v: float
    # Derived once here because ``step`` would otherwise redo them every step.
    soc_offset_c: Floats = field(init=False)
    cb3x3_f: Floats = field(init=False)
    cb2x2_f: Floats = field(init=False)
    hcs_per_rs: Floats = field(init=False)
    hcp_per_factor: Floats = field(init=False)

    def __post_init__(self) -> None:
        count = len(self.charge_max_c)
        for name in (
            "charge_max_c", "capacity_c", "cb3_f", "cb2_f", "cb1_f", "cb0_f", "rs_ohm",
            "resistance_factor",
        ):
            values = _floats(getattr(self, name))
            if len(values) != count:
                raise ValueError(f"CellBank.{name} must have one entry per cell ({count})")
            object.__setattr__(self, name, values)
        if min(self.capacity_c) <= 0 or min(self.rs_ohm) <= 0 or min(self.resistance_factor) <= 0:
            raise ValueError("CellBank capacities and resistances must be positive")
        pairs = zip(self.capacity_c, self.charge_max_c, strict=True)
        object.__setattr__(self, "soc_offset_c", tuple(c - q for c, q in pairs))
        object.__setattr__(self, "cb3x3_f", tuple(3.0 * c for c in self.cb3_f))
        object.__setattr__(self, "cb2x2_f", tuple(2.0 * c for c in self.cb2_f))
        object.__setattr__(self, "hcs_per_rs", tuple(self.hcs_gain / r for r in self.rs_ohm))
        object.__setattr__(
            self, "hcp_per_factor", tuple(self.hcp_gain / r for r in self.resistance_factor)
        )

    def rcp_ohm(self, k: int, soc: float) -> float:
        """Cell ``k``'s concentration-polarisation resistance at ``soc``."""
        growth = math.exp(-self.rcp_exponent * soc)
        return (self.rcp0_nominal_ohm + self.rcp1_at_empty_ohm * growth) * (
            self.resistance_factor[k]
        )

    def soc(self, k: int, qb_c: float) -> float:
        """progpy's soc of cell ``k``: 1 when full, 0 after ``capacity_c`` has been drawn."""
        return (qb_c + self.soc_offset_c[k]) / self.capacity_c[k]

    def bulk_capacitance_f(self, k: int, soc: float) -> float:
        """Cell ``k``'s ``Cb(soc)``, the cubic that shapes its open-circuit voltage."""
        return ((self.cb3_f[k] * soc + self.cb2_f[k]) * soc + self.cb1_f[k]) * soc + self.cb0_f[k]

    def charge_at_soc_c(self, k: int, soc: float) -> float:
        """The bulk charge ``qb`` that puts cell ``k`` at ``soc``."""
        return self.charge_max_c[k] - self.capacity_c[k] * (1.0 - soc)


def make_bank(
    cell: CellParams, *, capacity_factor: Iterable[float], resistance_factor: Iterable[float]
) -> CellBank:
    """Per-cell parameters for cells whose charge and resistance are scaled by the factors."""
    k = _floats(capacity_factor)
    r = _floats(resistance_factor)
    if len(k) != len(r) or not k:
        raise ValueError("capacity_factor and resistance_factor need one entry per cell each")
    if min(k) <= 0 or min(r) <= 0:
        raise ValueError("aging factors must be positive")
    return CellBank(
        charge_max_c=tuple(cell.charge_max_c * f for f in k),
        capacity_c=tuple(cell.capacity_c * f for f in k),
        cb3_f=tuple(cell.cb3_f * f for f in k),
        cb2_f=tuple(cell.cb2_f * f for f in k),
        cb1_f=tuple(cell.cb1_f * f for f in k),
        cb0_f=tuple(cell.cb0_f * f for f in k),
        rs_ohm=tuple(cell.rs_ohm * f for f in r),
        resistance_factor=r,
        tau_cs_s=cell.rs_ohm * cell.cs_f,
        ccp_nominal_f=cell.ccp_f,
        rcp0_nominal_ohm=cell.rcp0_ohm,
        rcp1_at_empty_ohm=cell.rcp1_ohm * math.exp(cell.rcp_exponent),
        rcp_exponent=cell.rcp_exponent,
        rp_ohm=cell.rp_ohm,
        ambient_k=cell.ambient_k,
        heat_capacity_j_k=cell.heat_capacity_j_k,
        ambient_transfer_w_k=cell.ambient_transfer_w_k,
        hcp_gain=cell.hcp_gain,
        hcs_gain=cell.hcs_gain,
        cutoff_v=cell.cutoff_v,
    )


def _floats(values: Iterable[float]) -> Floats:
    return tuple(float(v) for v in values)
