"""The agent's own cell model: an OCV table, a series resistance that grows near empty, one R-C.

    v = ocv(soc) - i r0 (1 + a exp(-b soc)) - v1,    dv1/dt = (i r1 - v1) / tau1

This is a new cell's characterisation, the way a bench test would measure it: the OCV table from
a C/50 discharge and (r0, r1, tau1, a, b) from a least-squares fit to a pulsed 0.2-2.8 C discharge
to cut-off (``bench/bench_onboard.py fit-cell`` re-derives them; the RMS voltage error was 6.7 mV).
Aging is not in here: the filter estimates a capacity scale and a resistance scale per series
group. ``soc`` is 1 minus the charge drawn over the nominal capacity; it may go slightly negative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

# Below the last measured point the curve falls off a cliff; a steep line keeps it monotone.
_SOC_GRID = np.concatenate([[-0.05], np.linspace(0.0, 1.0, 41)])
_OCV_GRID_V = np.array([
    2.5, 2.93, 3.3776, 3.5454, 3.6082, 3.6417, 3.6632, 3.6788, 3.6913, 3.702, 3.7116, 3.7208,
    3.7296, 3.7384, 3.7473, 3.7564, 3.7657, 3.7754, 3.7855, 3.796, 3.8069, 3.8184, 3.8303,
    3.8428, 3.8559, 3.8695, 3.8837, 3.8985, 3.914, 3.9302, 3.947, 3.9645, 3.9827, 4.0017,
    4.0214, 4.042, 4.0633, 4.0855, 4.1085, 4.1324, 4.1572, 4.184,
])


@dataclass(frozen=True, slots=True, kw_only=True)
class CellModel:
    """A new cell's equivalent-circuit parameters (one cell; a group of P scales them)."""

    capacity_ah: float = 2.16
    r0_ohm: float = 0.0548
    r1_ohm: float = 0.0682
    tau1_s: float = 9.80
    low_soc_gain: float = 50.0
    low_soc_rate: float = 66.9
    cutoff_v: float = 3.0

    def __post_init__(self) -> None:
        for name in ("capacity_ah", "r0_ohm", "r1_ohm", "tau1_s", "cutoff_v"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"CellModel.{name} must be positive, got {value!r}")


NEW_CELL = CellModel()


def ocv_v(soc: ArrayLike) -> NDArray[np.float64]:
    """Open-circuit voltage of one cell at ``soc`` (vectorised; clamps above full)."""
    s = np.asarray(soc, dtype=np.float64)
    low = _OCV_GRID_V[0] + (s - _SOC_GRID[0]) * (_OCV_GRID_V[1] - _OCV_GRID_V[0]) / 0.05
    return np.where(s < _SOC_GRID[0], low, np.interp(s, _SOC_GRID, _OCV_GRID_V))


def series_resistance_factor(soc: ArrayLike, cell: CellModel) -> NDArray[np.float64]:
    """How much r0 has grown at ``soc`` (1 when full; large near empty)."""
    s = np.maximum(np.asarray(soc, dtype=np.float64), -0.05)
    return 1.0 + cell.low_soc_gain * np.exp(-cell.low_soc_rate * s)
