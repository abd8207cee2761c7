"""The S x P pack: layout, sharing within groups, determinism, accounting."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from mavlink_sim.battery import PackSpec, PackState, endurance, new_pack, step

from .conftest import discharge


def test_pack_voltage_is_sum_of_series_groups(flown_pack: PackState) -> None:
    """The terminal voltage is the sum of the series groups' voltages."""
    assert flown_pack.voltage_v == pytest.approx(sum(flown_pack.cell_voltages_v), rel=1e-12)
    assert len(flown_pack.cell_voltages_v) == 4


def test_parallel_cells_keep_one_terminal_voltage(flown_pack: PackState) -> None:
    """Cells wired in parallel end each step at the same voltage despite their spread."""
    grid = flown_pack.cell_grid("cell_terminal_v")
    assert float(np.ptp(grid, axis=1).max()) < 1e-3
    assert float(np.ptp(flown_pack.cell_grid("cell_soc"), axis=1).max()) > 1e-3  # spread is real


def test_current_favours_the_less_resistive_cell(aged_pack: PackState) -> None:
    """From rest at equal voltage, the cell with the lowest resistance in a group drains most."""
    after = discharge(aged_pack, power_w=180.0, seconds=5.0)
    drawn = np.array(aged_pack.qb_c) - np.array(after.qb_c)
    drawn = drawn.reshape(4, 3)
    factor = np.array(aged_pack.bank.resistance_factor).reshape(4, 3)
    assert (drawn.argmax(axis=1) == factor.argmin(axis=1)).all()


def test_same_seed_gives_the_same_pack() -> None:
    """Two packs drawn with equal seeds are identical, cell by cell."""
    a = new_pack(PackSpec(), past_flights=60, rng=np.random.default_rng(7))
    b = new_pack(PackSpec(), past_flights=60, rng=np.random.default_rng(7))
    assert a == b


def test_different_seeds_give_different_spread() -> None:
    """The spread comes from the generator: another seed, other cells."""
    a = new_pack(PackSpec(), past_flights=60, rng=np.random.default_rng(7))
    b = new_pack(PackSpec(), past_flights=60, rng=np.random.default_rng(8))
    assert a.bank.capacity_c != b.bank.capacity_c


def test_new_default_pack_delivers_80_to_100_wh_at_light_load() -> None:
    """A new 4S3P pack of progpy cells gives 80-100 Wh at a light (40 W) load."""
    pack = new_pack(PackSpec(), past_flights=0, rng=np.random.default_rng(1))
    assert 80.0 < endurance(pack, power_w=40.0, dt_s=5.0).energy_wh < 100.0


def test_step_delivers_the_requested_power(aged_pack: PackState) -> None:
    """The current solved each step feeds the load exactly the power asked for."""
    after = step(aged_pack, power_w=175.0, dt_s=0.02)
    assert after.power_w == pytest.approx(175.0, rel=1e-9)
    assert after.current_a == pytest.approx(175.0 / after.voltage_v, rel=0.01)


def test_energy_and_charge_accumulate(aged_pack: PackState) -> None:
    """After 100 s at 150 W the pack reports ~4.17 Wh drawn and the matching charge."""
    after = discharge(aged_pack, power_w=150.0, seconds=100.0)
    assert after.energy_drawn_wh == pytest.approx(150.0 * 100.0 / 3600.0, rel=1e-6)
    mean_v = after.energy_drawn_wh / after.charge_drawn_ah
    assert 13.0 < mean_v < 16.8
    assert after.measured_charge_drawn_ah == pytest.approx(after.charge_drawn_ah)


def test_soc_falls_with_charge_drawn(flown_pack: PackState) -> None:
    """True soc drops roughly by the charge drawn over the pack's capacity."""
    expected = 1.0 - flown_pack.charge_drawn_ah / flown_pack.capacity_ah
    assert flown_pack.soc == pytest.approx(expected, abs=0.03)
    assert 0.0 < flown_pack.soc < 1.0


def test_cells_warm_under_load(flown_pack: PackState) -> None:
    """Ten minutes at 180 W warms the cells above the 19 C ambient."""
    assert flown_pack.temperature_c > 19.5


@pytest.mark.parametrize(
    ("power_w", "dt_s"), [(-1.0, 0.1), (float("nan"), 0.1), (100.0, 0.0), (100.0, float("inf"))]
)
def test_step_rejects_bad_arguments(aged_pack: PackState, power_w: float, dt_s: float) -> None:
    """Negative or non-finite power and non-positive or infinite dt raise ValueError."""
    with pytest.raises(ValueError):
        step(aged_pack, power_w=power_w, dt_s=dt_s)


@pytest.mark.parametrize("kwargs", [{"series_cells": 0}, {"parallel_cells": 9}])
def test_pack_spec_rejects_bad_layouts(kwargs: dict[str, Any]) -> None:
    """Layouts outside 1..14 S and 1..8 P raise ValueError."""
    with pytest.raises(ValueError):
        PackSpec(**kwargs)


@pytest.mark.parametrize("past_flights", [-1, 301])
def test_new_pack_rejects_flights_outside_the_curves(past_flights: int) -> None:
    """Flight counts outside 0..max_flights raise ValueError."""
    with pytest.raises(ValueError):
        new_pack(PackSpec(), past_flights=past_flights, rng=np.random.default_rng(0))
