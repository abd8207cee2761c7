"""The agent's own cell model: an OCV table, a lagged series resistance that grows near empty,
one R-C pair.

    v = ocv(soc) - i_f r0 (1 + a exp(-b soc)) - v1,    di_f/dt = (i - i_f) / tau0,
                                                        dv1/dt = (i r1 - v1) / tau1

This is a new cell's characterisation, the way a bench test would measure it, down to the
datasheet's 2.5 V floor: the OCV table from a C/10 discharge (its I R drop added back), and
(r0, tau0, r1, tau1, a, b) from a least-squares fit to a pulsed 0.2-2.8 C discharge (10-80 s
holds at 1 s steps), a fast-changing one (0.25-3 s holds at 0.25 s steps) and 0.5-2.5 C
constant-current discharges, each to the floor (``bench/bench_onboard.py fit-cell`` re-derives
them; RMS voltage error 3.4 mV overall, 12.3 mV below soc 0.1, where a loaded cell meets the
floor). The resistance ``r0`` is reached about a second after a current change (``tau0``), not
at once: the model without that lag (r0 instantaneous, fitted on slow pulses only) read the
smaller drop of fast load changes (gusts) as a lower resistance, under-explained the mean drop,
and so pulled soc and the learned capacity low (by 4-10 % in the co-simulation).
Aging is not in here: the filter estimates a capacity scale and a resistance scale per series
group. ``soc`` is 1 minus the charge drawn over the nominal capacity; it may go slightly negative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

# ``bench/bench_onboard.py fit-cell``: C/10 to the 2.5 V floor, finer where the cell empties.
# Below the first point the first segment's slope continues (steep: the curve falls off a cliff).
_SOC_GRID = np.array([
    -0.002119, 0.0025, 0.005, 0.0075, 0.01, 0.015, 0.02, 0.03, 0.04, 0.05, 0.075, 0.1, 0.125,
    0.15, 0.175, 0.2, 0.225, 0.25, 0.275, 0.3, 0.325, 0.35, 0.375, 0.4, 0.425, 0.45, 0.475, 0.5,
    0.525, 0.55, 0.575, 0.6, 0.625, 0.65, 0.675, 0.7, 0.725, 0.75, 0.775, 0.8, 0.825, 0.85,
    0.875, 0.9, 0.925, 0.95, 0.975, 1.0,
])
_OCV_GRID_V = np.array([
    2.5723, 2.9624, 3.0815, 3.1691, 3.2361, 3.3323, 3.3979, 3.4817, 3.5329, 3.5674,
    3.619, 3.6481, 3.6675, 3.682, 3.6938, 3.7041, 3.7135, 3.7225, 3.7313, 3.74, 3.7489,
    3.758, 3.7673, 3.777, 3.7871, 3.7976, 3.8085, 3.8199, 3.8319, 3.8443, 3.8574, 3.871,
    3.8851, 3.9, 3.9154, 3.9315, 3.9482, 3.9657, 3.9838, 4.0027, 4.0223, 4.0428, 4.064,
    4.086, 4.1089, 4.1326, 4.1573, 4.183,
])


@dataclass(frozen=True, slots=True, kw_only=True)
class CellModel:
    """A new cell's equivalent-circuit parameters (one cell; a group of P scales them)."""

    capacity_ah: float = 2.16
    r0_ohm: float = 0.0697
    r1_ohm: float = 0.0534
    tau1_s: float = 12.64
    low_soc_gain: float = 2.400
    low_soc_rate: float = 33.11
    cutoff_v: float = 2.5
    tau0_s: float = 1.049  # r0's drop lags the current by this much

    def __post_init__(self) -> None:
        for name in ("capacity_ah", "r0_ohm", "r1_ohm", "tau1_s", "cutoff_v", "tau0_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"CellModel.{name} must be positive, got {value!r}")


NEW_CELL = CellModel()


def _extended(soc_grid: NDArray[np.float64], ocv_grid_v: NDArray[np.float64],
              reach: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The table with one more point at each end, ``reach`` away, on the end segments' lines."""
    low_slope = (ocv_grid_v[1] - ocv_grid_v[0]) / (soc_grid[1] - soc_grid[0])
    high_slope = (ocv_grid_v[-1] - ocv_grid_v[-2]) / (soc_grid[-1] - soc_grid[-2])
    soc = np.concatenate([[soc_grid[0] - reach], soc_grid, [soc_grid[-1] + reach]])
    ocv = np.concatenate([[ocv_grid_v[0] - reach * low_slope], ocv_grid_v,
                          [ocv_grid_v[-1] + reach * high_slope]])
    return soc, ocv


# One np.interp instead of three passes: the end slopes continue to soc -1000 and 1001 (no
# filter or prediction state gets near either; beyond them the voltage would stay flat).
_SOC_EXT, _OCV_EXT_V = _extended(_SOC_GRID, _OCV_GRID_V, 1000.0)


def ocv_v(soc: ArrayLike) -> NDArray[np.float64]:
    """Open-circuit voltage of one cell at ``soc`` (vectorised; ``ocv_from_table`` of the
    agent's table)."""
    return np.interp(soc, _SOC_EXT, _OCV_EXT_V)


def ocv_from_table(soc: ArrayLike, soc_grid: NDArray[np.float64],
                   ocv_grid_v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Interpolate an OCV table; past either end, the end segment's slope continues.

    Above full the line is no cell's voltage; it is there so that a filter's sigma points past
    soc 1 still see the voltage move (a clamped table would tell them nothing and let a group's
    estimate drift off near full).
    """
    s = np.asarray(soc, dtype=np.float64)
    low_slope = (ocv_grid_v[1] - ocv_grid_v[0]) / (soc_grid[1] - soc_grid[0])
    high_slope = (ocv_grid_v[-1] - ocv_grid_v[-2]) / (soc_grid[-1] - soc_grid[-2])
    low = ocv_grid_v[0] + (s - soc_grid[0]) * low_slope
    high = ocv_grid_v[-1] + (s - soc_grid[-1]) * high_slope
    inside = np.interp(s, soc_grid, ocv_grid_v)
    return np.where(s < soc_grid[0], low, np.where(s > soc_grid[-1], high, inside))


def ocv_slope_v(soc: ArrayLike) -> NDArray[np.float64]:
    """d ocv / d soc at ``soc`` (V per unit soc; a centred difference over +-0.01)."""
    s = np.asarray(soc, dtype=np.float64)
    return (ocv_v(s + 0.01) - ocv_v(s - 0.01)) / 0.02


def series_resistance_factor(soc: ArrayLike, cell: CellModel) -> NDArray[np.float64]:
    """How much r0 has grown at ``soc`` (1 when full; large near empty)."""
    s = np.maximum(np.asarray(soc, dtype=np.float64), -0.05)
    return 1.0 + cell.low_soc_gain * np.exp(-cell.low_soc_rate * s)
