"""Fault detection and isolation from residuals against the battery filter and the power model.

Five residuals, each watched by a one-sided CUSUM (so isolated noise never reaches the
threshold; a fault must push the same way for several samples) and latched once it fires,
because none of these faults heals in flight:

- a series group reading ~0 V: a series cell loss (magnitude: groups lost);
- one group's voltage innovation below the others' (the differential cancels what all groups
  share, model error included): a parallel cell loss in that group (magnitude: cells lost,
  from the resistance step it implies);
- every group's innovation negative together while the measured current explains nothing: an
  unsensed parasitic draw (magnitude: amperes, from the common voltage step over the groups'
  resistance);
- measured current above what the power model asks for at this airspeed and climb, after the
  model's steady bias is learnt: a sensed parasitic draw (magnitude: amperes);
- ground speed along the track below the commanded cruise speed while cruising: a speed loss
  (magnitude: the fraction lost). Wind does not explain it: a multirotor holds its ground speed.
  Only steady samples count (the ground speed changed by no more than an acceleration bound over
  the last second): a leg too short to reach cruise speed, the acceleration out of a dwell or a
  hover and the braking into a bend are not slow flight (on the short legs of a replanned
  plan such transients would add up, leg after leg, to a false speed loss).

A damaged propulsion unit (the simulator's speed loss) is slower *and* draws more current: a
sensed-current alarm within ``speed_power_window_s`` of an isolated speed loss is that loss's
draw, so the power model's bias is re-based on it instead of a parasitic load being called (a
second replan for the same fault). Holding a current alarm until the speed can be checked
(``parasitic_hold_s``) is off by default: the vehicle is mostly dwelling when it fires, the
check came 20 s later, and a 40-flight campaign showed parasitic loads called 17 s later for
0.075 fewer replans per flight.

The CUSUM's last zero is the onset estimate. Isolation order follows how much each signature
explains: a shorted group explains every voltage and current change at that instant.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from missions.performance import PerformanceParams
from missions.scenario import FaultType
from onboard.estimators.battery import SHORTED_GROUP_V, BatteryEstimate
from onboard.estimators.power import model_power_w
from onboard.telemetry import TelemetrySample

AIRBORNE_POWER_FRAC = 0.5


@dataclass(frozen=True, slots=True, kw_only=True)
class DetectedFault:
    """An isolated fault: its type, when it began, how large it is and where."""

    type: FaultType
    onset_s: float
    detected_s: float
    magnitude: float  # cells lost | amperes | fraction of speed lost
    arrangement: str = ""  # cell_loss: "series" or "parallel"
    group: int = -1  # cell_loss: the series group
    sensed: bool = True  # parasitic_load: whether the current sensor sees it


@dataclass(frozen=True, slots=True, kw_only=True)
class DetectorParams:
    """Thresholds: CUSUM drift ``k`` and alarm level ``h`` per residual, plus persistence."""

    series_samples: int = 2
    differential_k_sigma: float = 1.5
    differential_h_sigma: float = 15.0
    common_k_sigma: float = 2.0
    common_h_sigma: float = 20.0
    current_k_a: float = 0.8
    current_h_a: float = 5.0
    speed_k: float = 0.04
    speed_h: float = 0.25
    # A speed-loss sample counts only if the ground speed held this steady over the window.
    speed_steady_window_s: float = 1.0
    speed_steady_accel_m_s2: float = 0.5
    speed_min_samples: int = 2  # steady samples are few on short legs, and transients are out
    # A damaged propulsion unit (a speed loss) also draws more current: a sensed-current alarm
    # waits this long for the speed to be checked on a steady cruising sample; a speed loss
    # isolated meanwhile (or within ``speed_power_window_s`` before it) takes the blame, and the
    # power model's bias is re-based on the new draw instead of a parasitic load being called.
    parasitic_hold_s: float = 0.0
    speed_power_window_s: float = 60.0
    min_samples: int = 3
    warmup_s: float = 30.0
    power_bias_tau_s: float = 60.0
    settle_s: float = 15.0  # after a battery fault, how long its transient may last

    def __post_init__(self) -> None:
        for name in ("differential_h_sigma", "common_h_sigma", "current_h_a", "speed_h",
                     "speed_steady_window_s", "speed_steady_accel_m_s2"):
            if not getattr(self, name) > 0:
                raise ValueError(f"DetectorParams.{name} must be positive")
        for name in ("parasitic_hold_s", "speed_power_window_s"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"DetectorParams.{name} must be >= 0")
        if self.speed_min_samples < 1:
            raise ValueError("DetectorParams.speed_min_samples must be >= 1")


@dataclass(slots=True)
class Cusum:
    """One-sided CUSUM with the time it last left zero and how many samples it has climbed."""

    k: float
    h: float
    value: float = 0.0
    started_s: float = math.nan
    count: int = 0
    acc: float = 0.0  # sum of the raw residual since the start (for magnitudes)
    first: float = math.nan  # the residual at the start

    def push(self, residual: float, now_s: float) -> None:
        nxt = self.value + residual - self.k
        if nxt <= 0.0:
            self.reset()
            return
        if self.value == 0.0:
            self.started_s, self.first = now_s, residual
        self.value = nxt
        self.count += 1
        self.acc += residual

    def reset(self) -> None:
        self.value, self.count, self.acc, self.started_s = 0.0, 0, 0.0, math.nan
        self.first = math.nan

    def fired(self, min_samples: int) -> bool:
        return self.value > self.h and self.count >= min_samples


@dataclass(slots=True)
class _Latches:
    series: set[int] = field(default_factory=set)
    parallel: set[int] = field(default_factory=set)
    parasitic: bool = False


class FaultDetector:
    """``update(sample, now_s, battery=..., ...)`` per sample; returns the faults new this sample."""

    def __init__(self, *, series_cells: int, params: PerformanceParams,
                 detector: DetectorParams | None = None) -> None:
        self._p = detector or DetectorParams()
        self._perf = params
        self._low_count = np.zeros(series_cells, dtype=int)
        self._low_since = np.full(series_cells, math.nan)
        self._diff = [Cusum(k=self._p.differential_k_sigma, h=self._p.differential_h_sigma)
                      for _ in range(series_cells)]
        self._common = Cusum(k=self._p.common_k_sigma, h=self._p.common_h_sigma)
        self._current = Cusum(k=self._p.current_k_a, h=self._p.current_h_a)
        self._speed = SpeedLossDetector(self._p)
        self._bias = 1.0
        self._ratio_sum = 0.0  # measured over modelled power since the current CUSUM started
        self._ratio_n = 0
        self._pending: DetectedFault | None = None  # a sensed-current alarm awaiting the speed
        self._airborne_s: float | None = None
        self._settle_until_s = -math.inf
        self._start_s: float | None = None
        self._latched = _Latches()
        self._faults: list[DetectedFault] = []

    @property
    def faults(self) -> tuple[DetectedFault, ...]:
        """Every fault isolated so far, in detection order."""
        return tuple(self._faults)

    def update(self, sample: TelemetrySample, now_s: float, *, battery: BatteryEstimate,
               cruise_speed_m_s: float | None = None, track_en: tuple[float, float] = (0.0, 0.0),
               wind_en_m_s: tuple[float, float] = (0.0, 0.0)) -> tuple[DetectedFault, ...]:
        """``cruise_speed_m_s`` is the commanded ground speed when cruising on ``track_en``."""
        if self._start_s is None:
            self._start_s = now_s
        new: list[DetectedFault] = []
        new += self._series(sample, now_s)
        if new:
            self._settle_until_s = now_s + self._p.settle_s
        warm = now_s - self._start_s >= self._p.warmup_s
        settling = now_s < self._settle_until_s
        new += self._sensed_current(sample, now_s, wind_en_m_s, warm and not settling)
        if settling:
            # The filter is still catching up with a pack that changed: its innovations say so.
            self._reset_voltage_cusums()
        else:
            found = self._voltage(battery, now_s, warm)
            if found:
                self._settle_until_s = now_s + self._p.settle_s
            new += found
        in_mission = sample.mode in ("", "MISSION")
        speed_fault = self._speed.update(
            now_s, sample.velocity_enu_m_s,
            cruise_speed_m_s=cruise_speed_m_s if in_mission else None, track_en=track_en)
        if speed_fault is not None:
            new.append(speed_fault)
        new += self._resolve_parasitic(now_s, speed_fault)
        self._faults += new
        return tuple(new)

    def _resolve_parasitic(self, now_s: float,
                           speed_fault: DetectedFault | None) -> list[DetectedFault]:
        """A pending sensed-current alarm: a speed loss's extra draw, or a parasitic load."""
        pending = self._pending
        if pending is None:
            return []
        speed = next((f for f in self._faults if f.type is FaultType.SPEED_LOSS), speed_fault)
        if speed is not None and pending.onset_s - speed.detected_s <= self._p.speed_power_window_s:
            # The propulsion damage explains the current: re-base the model on the new draw.
            if self._ratio_n:
                self._bias = min(max(self._ratio_sum / self._ratio_n, 0.8), 1.25)
            self._current = Cusum(k=self._current.k, h=self._current.h)
            self._ratio_sum, self._ratio_n = 0.0, 0
            self._latched.parasitic = False
            self._pending = None
            return []
        if self._speed.verified_normal or now_s - pending.detected_s >= self._p.parasitic_hold_s:
            self._pending = None
            return [dataclasses.replace(pending, detected_s=now_s)]
        return []

    def _reset_voltage_cusums(self) -> None:
        self._common = Cusum(k=self._common.k, h=self._common.h)
        self._diff = [Cusum(k=c.k, h=c.h) for c in self._diff]

    def _series(self, sample: TelemetrySample, now_s: float) -> list[DetectedFault]:
        volts = np.asarray(sample.cell_voltages_v)
        low = volts < SHORTED_GROUP_V
        self._low_since = np.where(low & (self._low_count == 0), now_s, self._low_since)
        self._low_count = np.where(low, self._low_count + 1, 0)
        out = []
        for g in np.flatnonzero(self._low_count >= self._p.series_samples):
            if int(g) not in self._latched.series:
                self._latched.series.add(int(g))
                out.append(DetectedFault(
                    type=FaultType.CELL_LOSS, onset_s=float(self._low_since[g]) - 0.5,
                    detected_s=now_s, magnitude=float(len(self._latched.series)),
                    arrangement="series", group=int(g)))
        return out

    def _voltage(self, b: BatteryEstimate, now_s: float, warm: bool) -> list[DetectedFault]:
        # Plain floats: for a pack's handful of groups numpy's per-call cost was most of it.
        groups = [g for g, on in enumerate(b.active) if on and g not in self._latched.series]
        if len(groups) < 2 or not warm:
            return []
        innov = [float(b.innovation_v[g]) for g in groups]
        std = [float(b.innovation_std_v[g]) for g in groups]
        common = _total(innov) / len(groups)
        # Model error is shared by all groups, so averaging does not shrink it.
        common_std = math.sqrt(_total([s * s for s in std]) / len(groups) / len(groups)
                               + 0.008**2)
        med = _median(innov)
        out: list[DetectedFault] = []
        for g, i, s in zip(groups, innov, std, strict=True):
            self._diff[g].push(-(i - med) / s, now_s)
        self._common.push(-common / common_std, now_s)
        for g in groups:
            c = self._diff[g]
            if g in self._latched.parallel or not c.fired(self._p.min_samples):
                continue
            self._latched.parallel.add(int(g))
            out.append(DetectedFault(
                type=FaultType.CELL_LOSS, onset_s=c.started_s - 0.5, detected_s=now_s,
                magnitude=self._cells_lost(b, int(g), c), arrangement="parallel", group=int(g)))
        if not self._latched.parasitic and self._common.fired(self._p.min_samples) and not out:
            self._latched.parasitic = True
            step_v = self._common.first * common_std
            amps = step_v / float(np.mean(b.fast_resistance_ohm[groups]))
            out.append(DetectedFault(
                type=FaultType.PARASITIC_LOAD, onset_s=self._common.started_s - 0.5,
                detected_s=now_s, magnitude=max(amps, 0.0), sensed=False))
        return out

    def _cells_lost(self, b: BatteryEstimate, g: int, c: Cusum) -> float:
        live = b.parallel_live[g]
        step_v = c.first * float(b.innovation_std_v[g])
        r_fast = float(b.fast_resistance_ohm[g])
        current = max(b.current_a, 1e-3)
        ratio = step_v / (current * r_fast)  # r_new / r_old - 1 = n / (P - n)
        cells = live * ratio / (1.0 + ratio)
        return float(min(max(round(cells), 1), live - 1))

    def _sensed_current(self, sample: TelemetrySample, now_s: float,
                        wind_en: tuple[float, float], warm: bool) -> list[DetectedFault]:
        v = sample.voltage_v
        model_w = self._model_power_w(sample, wind_en)
        measured_w = v * sample.current_a
        # On the ground the rotors idle and the flight model means nothing.
        if v <= 0 or measured_w < AIRBORNE_POWER_FRAC * model_w:
            return []
        if self._airborne_s is None:
            self._airborne_s = now_s
        if now_s - self._airborne_s < self._p.warmup_s:
            warm = False
        ratio = measured_w / model_w
        residual_a = (measured_w - self._bias * model_w) / v
        if warm and not self._latched.parasitic:
            self._current.push(residual_a, now_s)
        if self._current.value == 0.0:
            # Learn the model's steady bias only while nothing is building up.
            alpha = 1.0 / self._p.power_bias_tau_s
            self._bias = min(max(self._bias + alpha * (ratio - self._bias), 0.8), 1.25)
            self._ratio_sum, self._ratio_n = 0.0, 0
        elif not self._latched.parasitic:
            self._ratio_sum += ratio
            self._ratio_n += 1
        if self._latched.parasitic or not self._current.fired(self._p.min_samples):
            return []
        self._latched.parasitic = True
        amps = self._current.acc / self._current.count
        self._pending = DetectedFault(
            type=FaultType.PARASITIC_LOAD, onset_s=self._current.started_s - 0.5,
            detected_s=now_s, magnitude=amps, sensed=True)
        return []

    @property
    def power_bias(self) -> float:
        """Measured over modelled power, learnt while no fault builds up (1 before any data)."""
        return self._bias

    def _model_power_w(self, sample: TelemetrySample, wind_en: tuple[float, float]) -> float:
        return model_power_w(sample, self._perf, wind_en)


def _total(values: list[float]) -> float:
    """Added one by one, as numpy adds so few (the builtin sum compensates from Python 3.12)."""
    total = 0.0
    for v in values:
        total += v
    return total


def _median(values: list[float]) -> float:
    ordered = sorted(values)
    mid = len(ordered) // 2
    return ordered[mid] if len(ordered) % 2 else (ordered[mid - 1] + ordered[mid]) / 2.0


class SpeedLossDetector:
    """Ground speed along the track against the commanded cruise speed, on steady samples only.

    ``update`` takes every sample (the steadiness test needs the speed history); a sample is
    pushed into the CUSUM only while cruising (``cruise_speed_m_s`` given) and steady: a sample
    between ``window`` and ``3 * window`` old exists, and the horizontal ground speed differs from
    it by at most ``speed_steady_accel_m_s2`` times their separation. A real speed loss is steady
    at its lower speed a second after it sets in; accelerating and braking are not. The CUSUM
    starts again from zero on every sample that is not cruising (a dwell, a hover, a landing).
    """

    def __init__(self, params: DetectorParams) -> None:
        self._p = params
        self._cusum = Cusum(k=params.speed_k, h=params.speed_h)
        self._history: deque[tuple[float, float]] = deque()
        self._latched = False
        self.verified_normal = False  # this sample: steady, cruising, at the commanded speed

    @property
    def value(self) -> float:
        """The CUSUM's current level (0 when nothing builds up)."""
        return self._cusum.value

    def steady(self, now_s: float, speed_m_s: float) -> bool:
        """Whether ``speed_m_s`` now has held within the acceleration bound (history as kept)."""
        window = self._p.speed_steady_window_s
        ref = next((h for h in reversed(self._history) if h[0] <= now_s - window), None)
        if ref is None or now_s - ref[0] > 3.0 * window:
            return False
        return abs(speed_m_s - ref[1]) <= self._p.speed_steady_accel_m_s2 * (now_s - ref[0])

    def update(self, now_s: float, velocity_enu_m_s: tuple[float, float, float], *,
               cruise_speed_m_s: float | None,
               track_en: tuple[float, float]) -> DetectedFault | None:
        """The speed loss, on the sample that isolates it (once per flight); None otherwise."""
        ve, vn = float(velocity_enu_m_s[0]), float(velocity_enu_m_s[1])
        speed = math.hypot(ve, vn)
        steady = self.steady(now_s, speed)
        window = self._p.speed_steady_window_s
        self._history.append((now_s, speed))
        while self._history and self._history[0][0] < now_s - 3.0 * window:
            self._history.popleft()
        self.verified_normal = False
        if cruise_speed_m_s is None or cruise_speed_m_s <= 0:
            # A build-up does not outlive its leg: carried across a dwell, a few noisy samples
            # before it would set the onset estimate of a loss that begins on the next leg.
            self._cusum.reset()
            return None
        if self._latched or not steady:
            return None
        along = ve * track_en[0] + vn * track_en[1]
        residual = 1.0 - along / cruise_speed_m_s
        self.verified_normal = residual < self._p.speed_k
        self._cusum.push(residual, now_s)
        if not self._cusum.fired(self._p.speed_min_samples):
            return None
        self._latched = True
        lost = self._cusum.acc / self._cusum.count
        return DetectedFault(type=FaultType.SPEED_LOSS, onset_s=self._cusum.started_s - 0.5,
                             detected_s=now_s, magnitude=min(max(lost, 0.0), 0.95))
