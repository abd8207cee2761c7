"""Battery state and aged parameters from cell voltages and the measured current (a UKF).

Each series group (P cells in parallel) is a scaled copy of the new cell of ``cell_model``:
capacity ``P_live Q cap_scale`` and resistances ``r / P_live * r_scale``. Per group the filter
tracks

    x = [soc, v1 (R-C voltage, V), cap_scale, r_scale, extra_a (unsensed current, A)]

starting from a new pack (scales 1) and learning the aged ones as the pack is used. The r0 drop
follows the measured current through the cell model's lag (``tau0_s``, an input filter outside
the state): read as instantaneous, the smaller drop of fast load changes taught the filter a low
resistance, and through the mean drop it then left unexplained a low soc and capacity. ``extra_a``
stays pinned at 0 until fault isolation says a draw is hiding upstream of the current sensor;
isolation also removes a shorted group or the cells lost from a group (``apply_*``), because a
filter that must discover a step change through a random walk takes minutes to do so. Given the
fault's onset, ``apply_*`` also rewinds the filter to just before it and replays the samples
since under the corrected model, so what the filter absorbed while the fault was unknown (a
lower soc, a higher resistance) does not linger in the estimates.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from onboard.estimators.cell_model import (
    NEW_CELL, CellModel, ocv_slope_v, ocv_v, series_resistance_factor,
)
from onboard.estimators.ukf import SigmaWeights, ukf_step
from onboard.telemetry import TelemetrySample

Array = NDArray[np.float64]
SOC, V1, CAP, RES, EXTRA = range(5)
N_STATES = 5
_SECONDS_PER_HOUR = 3600.0
# A group below this reads as shorted (a series cell loss), not as an empty cell.
SHORTED_GROUP_V = 1.5
# soc from one voltage reading: at rest, its noise and the model error over the OCV's slope;
# under load, plus the uncertainty of the I R drop added back, up to the loaded maximum.
INIT_SOC_STD = 0.03
LOADED_INIT_SOC_STD = 0.08
# How far a charge step may have moved the soc: most of a pack (the voltage then pins it).
CHARGE_STEP_SOC_STD = 0.3


@dataclass(frozen=True, slots=True, kw_only=True)
class BatteryFilterParams:
    """Noise levels and priors; the defaults suit 10 mV cell-voltage and 0.2 A current noise."""

    voltage_noise_v: float = 0.010
    current_noise_a: float = 0.20
    model_error_v: float = 0.008
    cap_scale_std: float = 0.12
    res_scale_std: float = 0.25
    cap_walk_per_sqrt_s: float = 2e-5
    res_walk_per_sqrt_s: float = 5e-4
    v1_walk_per_sqrt_s: float = 1e-3
    extra_walk_a_per_sqrt_s: float = 0.02

    def __post_init__(self) -> None:
        for name in ("voltage_noise_v", "current_noise_a", "model_error_v", "cap_scale_std",
                     "res_scale_std"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"BatteryFilterParams.{name} must be positive, got {value!r}")


@dataclass(frozen=True, slots=True, kw_only=True)
class BatteryEstimate:
    """The filter after one sample. Arrays are per series group (read-only copies)."""

    time_s: float
    active: tuple[bool, ...]
    parallel_live: tuple[int, ...]
    cell: CellModel
    mean: Array  # (groups, 5) in the state order of the module docstring
    cov: Array  # (groups, 5, 5)
    innovation_v: Array  # measured minus predicted group voltage, before the update
    innovation_std_v: Array
    current_a: float  # the measured current this sample used
    started_s: float = math.nan  # when the filter took its first sample (vehicle time)
    fast_share: float = 1.0  # how much of r0's drop a current change shows within one sample

    @property
    def age_s(self) -> float:
        """How long the filter has been running: its band is its prior's for the first minutes."""
        return self.time_s - self.started_s if math.isfinite(self.started_s) else 0.0

    @property
    def soc(self) -> Array:
        return self.mean[:, SOC]

    @property
    def capacity_ah(self) -> Array:
        """Usable charge of each group's live cells, aged (0 for a removed group)."""
        live = np.array(self.parallel_live, dtype=np.float64)
        return np.where(self.active, live * self.cell.capacity_ah * self.mean[:, CAP], 0.0)

    @property
    def resistance_ohm(self) -> Array:
        """Each group's DC resistance (r0 + r1) away from the low-soc rise."""
        live = np.maximum(np.array(self.parallel_live, dtype=np.float64), 1.0)
        return (self.cell.r0_ohm + self.cell.r1_ohm) / live * self.mean[:, RES]

    @property
    def fast_resistance_ohm(self) -> Array:
        """The part of each group's resistance that acts within one sample (r0's, lagged)."""
        live = np.maximum(np.array(self.parallel_live, dtype=np.float64), 1.0)
        return self.cell.r0_ohm * self.fast_share / live * self.mean[:, RES]

    @property
    def extra_current_a(self) -> float:
        """Estimated unsensed draw (0 unless isolation enabled it)."""
        act = np.array(self.active)
        return float(np.mean(self.mean[act, EXTRA])) if act.any() else 0.0

    @property
    def charge_left_ah(self) -> float:
        """Charge above empty in the emptiest active group."""
        left = self.soc * self.capacity_ah
        return float(np.min(left[np.array(self.active)]))


class BatteryEstimator:
    """``update(sample, now_s)`` once per telemetry sample; ``apply_*`` after fault isolation."""

    def __init__(
        self,
        *,
        series_cells: int,
        parallel_cells: int,
        cell: CellModel = NEW_CELL,
        params: BatteryFilterParams | None = None,
    ) -> None:
        if series_cells < 1 or parallel_cells < 1:
            raise ValueError("a pack needs at least one group of at least one cell")
        self._cell = cell
        self._params = params or BatteryFilterParams()
        self._weights = SigmaWeights.merwe(N_STATES)
        self._active = np.ones(series_cells, dtype=bool)
        self._live = np.full(series_cells, float(parallel_cells))
        self._extra_enabled = np.zeros(series_cells, dtype=bool)
        self._mean: Array | None = None
        self._cov: Array | None = None
        self._last_s: float | None = None
        self._started_s = math.nan
        self._i_fast = 0.0  # the current as r0's lagged drop sees it (cell_model's i_f)
        self._fast_share = 1.0
        self._estimate: BatteryEstimate | None = None
        # (time, volts, current, mean after, cov after, lagged current after) of recent
        # samples, for rewinds.
        self._history: deque[tuple[float, Array, float, Array, Array, float]] = deque(maxlen=120)

    @property
    def estimate(self) -> BatteryEstimate | None:
        return self._estimate

    def apply_series_loss(self, group: int, *, onset_s: float | None = None) -> None:
        self._rewound(onset_s, lambda: self._active.__setitem__(group, False))

    def apply_parallel_loss(self, group: int, cells: int, *, onset_s: float | None = None) -> None:
        """``cells`` of ``group`` disconnected: the rest keep their soc and share its current."""
        def change() -> None:
            self._live[group] = max(self._live[group] - cells, 1.0)
            if self._cov is not None:
                self._cov[group, RES, RES] += 0.03**2
        self._rewound(onset_s, change)

    def apply_unsensed_draw(self, current_a: float, *, onset_s: float | None = None) -> None:
        """Start estimating a draw the sensor misses; the step it caused is its, not aging's."""
        def change() -> None:
            if self._mean is None or self._cov is None:
                return
            self._extra_enabled[:] = True
            self._mean[:, EXTRA] = current_a
            self._cov[:, EXTRA, :] = 0.0
            self._cov[:, :, EXTRA] = 0.0
            self._cov[:, EXTRA, EXTRA] = (0.25 * current_a + 0.5) ** 2
        self._rewound(onset_s, change)

    def apply_charge_step(self, *, onset_s: float | None = None) -> None:
        """Let the filter find that the pack lost charge at once (its soc as uncertain as at a
        start from a loaded voltage): the other reading of a voltage step at an unchanged
        current, which ``apply_unsensed_draw`` takes for a draw the sensor misses."""
        def change() -> None:
            if self._cov is not None:
                self._cov[:, SOC, SOC] += CHARGE_STEP_SOC_STD**2
        self._rewound(onset_s, change)

    def fork(self) -> BatteryEstimator:
        """An independent copy, to follow another reading of the same samples."""
        return copy.deepcopy(self)

    def _rewound(self, onset_s: float | None, change: Callable[[], None]) -> None:
        """Apply ``change`` as of ``onset_s`` (rewind, change, replay), or now without one."""
        before = [h for h in self._history if onset_s is not None and h[0] < onset_s]
        if not before:
            change()
            self._republish()
            return
        replay = [h for h in self._history if h[0] >= onset_s]  # type: ignore[operator]
        t0, _, _, mean, cov, i_fast = before[-1]
        self._mean, self._cov, self._last_s = mean.copy(), cov.copy(), t0
        self._i_fast = i_fast
        while self._history and self._history[-1][0] >= onset_s:  # type: ignore[operator]
            self._history.pop()
        change()
        for t, volts, current, _, _, _ in replay:
            self._advance(volts, current, t)
        self._republish()

    def _republish(self) -> None:
        """The estimate again from the corrected state: what ``assess`` reads next must be it."""
        if self._estimate is None or self._mean is None or self._cov is None:
            return
        self._estimate = dataclasses.replace(
            self._estimate, active=tuple(bool(a) for a in self._active),
            parallel_live=tuple(int(p) for p in self._live),
            mean=_frozen(self._mean), cov=_frozen(self._cov),
            innovation_v=_frozen(np.where(self._active, self._estimate.innovation_v, 0.0)))

    def update(self, sample: TelemetrySample, now_s: float) -> BatteryEstimate:
        volts = np.asarray(sample.cell_voltages_v, dtype=np.float64)
        if volts.shape != self._active.shape:
            raise ValueError(
                f"expected {self._active.size} cell voltages, got {volts.size}"
            )
        innovation, s = self._advance(volts, float(sample.current_a), now_s)
        assert self._mean is not None and self._cov is not None
        self._estimate = BatteryEstimate(
            time_s=now_s, active=tuple(bool(a) for a in self._active),
            parallel_live=tuple(int(p) for p in self._live), cell=self._cell,
            mean=_frozen(self._mean), cov=_frozen(self._cov),
            innovation_v=_frozen(innovation), innovation_std_v=_frozen(np.sqrt(s)),
            current_a=float(sample.current_a), started_s=self._started_s,
            fast_share=self._fast_share,
        )
        return self._estimate

    def _advance(self, volts: Array, current: float, now_s: float) -> tuple[Array, Array]:
        if self._mean is None or self._cov is None or self._last_s is None:
            self._i_fast = current  # a steady load so far (or none)
            self._initialise(volts, current)
            self._started_s = now_s
            innovation = np.zeros_like(volts)
            s = np.full_like(volts, self._params.voltage_noise_v**2)
        else:
            dt = max(now_s - self._last_s, 1e-3)
            # The current held since the last sample, through r0's lag.
            self._fast_share = 1.0 - math.exp(-dt / self._cell.tau0_s)
            self._i_fast += (current - self._i_fast) * self._fast_share
            self._mean, self._cov, innovation, s = self._step(volts, current, dt)
        self._last_s = now_s
        assert self._mean is not None and self._cov is not None
        self._history.append((now_s, volts, current, self._mean.copy(), self._cov.copy(),
                              self._i_fast))
        return innovation, s

    def _initialise(self, volts: Array, current: float) -> None:
        """Soc from the voltage with the new cell's I R drop added back (never above full)."""
        p, cell = self._params, self._cell
        r_total = (cell.r0_ohm + cell.r1_ohm) / self._live
        # The R-C pair is anywhere between empty (the load has just come on: a take-off) and
        # charged (a steady load): start half way, that wide.
        v1 = 0.5 * current * cell.r1_ohm / self._live
        rest_v = volts + current * cell.r0_ohm / self._live + v1
        grid = np.linspace(-0.05, 1.0, 421)
        soc = np.interp(rest_v, ocv_v(grid), grid)
        # The I R drop added back is as uncertain as the aged resistance (res_scale_std).
        slope = ocv_slope_v(soc)
        drop_std = abs(current) * r_total * p.res_scale_std / np.maximum(slope, 0.2)
        soc_std = np.minimum(np.hypot(INIT_SOC_STD, drop_std), LOADED_INIT_SOC_STD)
        g = volts.size
        self._mean = np.zeros((g, N_STATES))
        self._mean[:, SOC] = soc
        self._mean[:, V1] = v1
        self._mean[:, CAP] = 1.0
        self._mean[:, RES] = 1.0
        diag = [0.0, 0.02**2, p.cap_scale_std**2, p.res_scale_std**2, 1e-8]
        self._cov = np.tile(np.diag(diag), (g, 1, 1))
        self._cov[:, SOC, SOC] = soc_std**2
        self._cov[:, V1, V1] = 0.02**2 + v1**2

    def _step(self, volts: Array, current: float, dt: float) -> tuple[Array, Array, Array, Array]:
        assert self._mean is not None and self._cov is not None
        cell, p = self._cell, self._params
        live = self._live[:, None]
        decay = math.exp(-dt / cell.tau1_s)

        def transition(x: Array) -> Array:
            i = current + x[..., EXTRA]
            out = x.copy()
            capacity_ah = live * cell.capacity_ah * np.maximum(x[..., CAP], 0.2)
            out[..., SOC] = x[..., SOC] - i * dt / (_SECONDS_PER_HOUR * capacity_ah)
            r1 = cell.r1_ohm / live * x[..., RES]
            out[..., V1] = x[..., V1] * decay + i * r1 * (1.0 - decay)
            return out

        i_fast = self._i_fast

        def measure(x: Array) -> Array:
            i = i_fast + x[..., EXTRA]
            r0 = cell.r0_ohm / live * x[..., RES] * series_resistance_factor(x[..., SOC], cell)
            return ocv_v(x[..., SOC]) - i * r0 - x[..., V1]

        capacity_ah = self._live * cell.capacity_ah
        soc_noise = p.current_noise_a * dt / (_SECONDS_PER_HOUR * capacity_ah)
        extra_walk = np.where(self._extra_enabled, p.extra_walk_a_per_sqrt_s**2 * dt, 0.0)
        res_walk = np.where(self._extra_enabled, 0.1 * p.res_walk_per_sqrt_s, p.res_walk_per_sqrt_s)
        q = np.zeros((volts.size, N_STATES, N_STATES))
        q[:, SOC, SOC] = soc_noise**2 + 1e-9 * dt
        q[:, V1, V1] = p.v1_walk_per_sqrt_s**2 * dt
        q[:, CAP, CAP] = p.cap_walk_per_sqrt_s**2 * dt
        q[:, RES, RES] = res_walk**2 * dt
        q[:, EXTRA, EXTRA] = extra_walk
        r0_group = cell.r0_ohm * self._fast_share / self._live * self._mean[:, RES]
        meas_var = p.voltage_noise_v**2 + p.model_error_v**2 + (r0_group * p.current_noise_a) ** 2
        mean, cov, innovation, s = ukf_step(
            self._mean, self._cov, weights=self._weights, transition=transition,
            measure=measure, process_cov=q, measurement_var=meas_var, measurement=volts,
            update_mask=self._active & (volts > SHORTED_GROUP_V),
        )
        pinned = ~self._extra_enabled
        mean[pinned, EXTRA] = 0.0
        cov[pinned, EXTRA, :] = 0.0
        cov[pinned, :, EXTRA] = 0.0
        cov[pinned, EXTRA, EXTRA] = 1e-8
        return mean, cov, np.where(self._active, innovation, 0.0), s


def _frozen(values: Array) -> Array:
    out = np.array(values, dtype=np.float64, copy=True)
    out.setflags(write=False)
    return out
