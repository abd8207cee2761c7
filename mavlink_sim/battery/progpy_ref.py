"""NASA progpy's ``BatteryCircuit`` as the reference the port is checked against.

Only tests and ``bench/bench_battery.py`` use this module, and progpy is imported on first use,
so the simulator never needs it. Both sides are driven the same way: one cell, a load given as
current or power as a function of time, power turned into current at the start of each step
from the terminal voltage (``BatteryCircuit`` has no instantaneous ohmic drop, so ``P / v`` is
exact at that instant). progpy steps with its own forward Euler ``next_state``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from mavlink_sim.battery.aging import AgingParams
from mavlink_sim.battery.pack import PackSpec, PackState, new_pack
from mavlink_sim.battery.step import step

LoadFn = Callable[[float], float]


@dataclass(frozen=True, slots=True, kw_only=True)
class Trace:
    """A discharge sampled on a regular grid, up to the first sample below cut-off."""

    time_s: tuple[float, ...]
    voltage_v: tuple[float, ...]
    cutoff_time_s: float  # when the voltage first fell below cut-off (max time if never)


def flight_like_cell_power_w(t: float) -> float:
    """Per-cell power: hover-cruise blocks plus a gusty ripple, 7-21 W (84-250 W for 4S3P)."""
    block = 15.0 if (t // 45.0) % 2 == 0 else 10.0
    return block + 4.0 * math.sin(t / 7.0) + 2.0 * math.sin(t / 1.3)


def progpy_available() -> bool:
    try:
        import progpy.models  # noqa: F401
    except ImportError:
        return False
    return True


def progpy_version() -> str:
    import progpy

    return str(getattr(progpy, "__version__", "unknown"))


def make_progpy_cell() -> Any:
    """A progpy ``BatteryCircuit`` with its default parameters and no noise."""
    from progpy.models import BatteryCircuit

    return BatteryCircuit(process_noise=0.0, measurement_noise=0.0)


def discharge_progpy(
    *,
    load: LoadFn,
    load_is_power: bool,
    dt_s: float = 0.1,
    sample_s: float = 1.0,
    max_time_s: float = 7200.0,
    cutoff_v: float = 3.0,
) -> Trace:
    """Discharge one progpy cell under ``load(t)`` (A, or W when ``load_is_power``)."""
    model = make_progpy_cell()
    x = model.initialize()
    voltage = float(model.output(x)["v"])

    def advance(t: float) -> float:
        nonlocal x, voltage
        amps = load(t) / voltage if load_is_power else load(t)
        x = model.next_state(x, model.InputContainer({"i": amps}), dt_s)
        voltage = float(model.output(x)["v"])
        return voltage

    return _run(advance, dt_s=dt_s, sample_s=sample_s, max_time_s=max_time_s, cutoff_v=cutoff_v)


def single_cell_spec() -> PackSpec:
    """A 1S1P pack of one new progpy-default cell, without manufacturing spread."""
    return PackSpec(
        series_cells=1,
        parallel_cells=1,
        aging=AgingParams(capacity_spread_new=0.0, resistance_spread_new=0.0),
    )


def discharge_port(
    *,
    load: LoadFn,
    load_is_power: bool,
    dt_s: float = 0.1,
    sample_s: float = 1.0,
    max_time_s: float = 7200.0,
    spec: PackSpec | None = None,
) -> Trace:
    """The same discharge on the port; ``spec`` (default one cell) must be spread-free.

    For a pack, ``load`` is per cell and scaled up by the cell count, and the voltage reported
    is per series cell, so any spread-free S x P pack must trace the single progpy cell.
    """
    spec = spec or single_cell_spec()
    cells = spec.series_cells * spec.parallel_cells
    state: PackState = new_pack(spec, past_flights=0, rng=np.random.default_rng(0))

    def advance(t: float) -> float:
        nonlocal state
        if load_is_power:
            power = load(t) * cells
        else:  # a current load: the power that draws it at the present voltage
            power = load(t) * spec.parallel_cells * state.voltage_v
        state = step(state, power_w=power, dt_s=dt_s)
        return state.voltage_v / spec.series_cells

    return _run(
        advance, dt_s=dt_s, sample_s=sample_s, max_time_s=max_time_s, cutoff_v=spec.cell.cutoff_v
    )


def _run(
    advance: Callable[[float], float],
    *,
    dt_s: float,
    sample_s: float,
    max_time_s: float,
    cutoff_v: float,
) -> Trace:
    per_sample = round(sample_s / dt_s)
    if per_sample < 1 or abs(per_sample * dt_s - sample_s) > 1e-9:
        raise ValueError("sample_s must be a whole multiple of dt_s")
    times: list[float] = []
    volts: list[float] = []
    n_steps = round(max_time_s / dt_s)
    cutoff_time = max_time_s
    for n in range(n_steps):
        voltage = advance(n * dt_s)
        if (n + 1) % per_sample == 0:
            times.append((n + 1) * dt_s)
            volts.append(voltage)
        if voltage < cutoff_v:
            cutoff_time = (n + 1) * dt_s
            break
    return Trace(time_s=tuple(times), voltage_v=tuple(volts), cutoff_time_s=cutoff_time)
