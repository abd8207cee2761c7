"""The float port against NASA progpy's BatteryCircuit over full discharges."""

from __future__ import annotations

import numpy as np
import pytest

from mavlink_sim.battery import AgingParams, PackSpec
from mavlink_sim.battery.progpy_ref import Trace, discharge_port, discharge_progpy
from mavlink_sim.battery.progpy_ref import flight_like_cell_power_w as flight_like_power_w

pytest.importorskip("progpy")

CELL_CURRENT_A = 4.0  # ~1.9 C: the per-cell current of a 4S3P pack at ~180 W


@pytest.fixture(scope="module")
def progpy_constant() -> Trace:
    return discharge_progpy(load=lambda t: CELL_CURRENT_A, load_is_power=False)


@pytest.fixture(scope="module")
def progpy_varying() -> Trace:
    return discharge_progpy(load=flight_like_power_w, load_is_power=True)


def max_relative_error(reference: Trace, port: Trace) -> float:
    n = min(len(reference.voltage_v), len(port.voltage_v))
    assert reference.time_s[:n] == pytest.approx(port.time_s[:n])
    ref = np.array(reference.voltage_v[:n])
    return float(np.max(np.abs(np.array(port.voltage_v[:n]) - ref) / ref))


@pytest.mark.parametrize("dt_s", [0.1, 1.0])
def test_constant_current_voltage_within_one_percent(progpy_constant: Trace, dt_s: float) -> None:
    """At 4 A to cut-off the port's voltage stays within 1 % of progpy's, at 10 Hz and 1 Hz."""
    port = discharge_port(load=lambda t: CELL_CURRENT_A, load_is_power=False, dt_s=dt_s)
    assert 1200.0 < progpy_constant.cutoff_time_s < 7200.0  # a full discharge to cut-off
    assert max_relative_error(progpy_constant, port) < 0.01


@pytest.mark.parametrize("dt_s", [0.02, 0.1])
def test_varying_power_voltage_within_one_percent(progpy_varying: Trace, dt_s: float) -> None:
    """Under a flight-like varying power the port's voltage stays within 1 % of progpy's."""
    port = discharge_port(load=flight_like_power_w, load_is_power=True, dt_s=dt_s)
    assert 1200.0 < progpy_varying.cutoff_time_s < 7200.0
    assert max_relative_error(progpy_varying, port) < 0.01


def test_varying_power_cutoff_time_within_one_percent(progpy_varying: Trace) -> None:
    """The port reaches cut-off within 1 % of the time progpy does under the same power."""
    port = discharge_port(load=flight_like_power_w, load_is_power=True, dt_s=0.1)
    assert port.cutoff_time_s == pytest.approx(progpy_varying.cutoff_time_s, rel=0.01)


def test_spread_free_pack_traces_one_progpy_cell(progpy_varying: Trace) -> None:
    """A spread-free 4S3P pack at 12x the cell's power has 4x its voltage, within 1 %."""
    spec = PackSpec(
        series_cells=4,
        parallel_cells=3,
        aging=AgingParams(capacity_spread_new=0.0, resistance_spread_new=0.0),
    )
    port = discharge_port(load=flight_like_power_w, load_is_power=True, dt_s=0.1, spec=spec)
    assert max_relative_error(progpy_varying, port) < 0.01
