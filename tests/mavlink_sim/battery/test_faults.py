"""Pack faults: series cell loss, parallel cell loss, parasitic load seen or unseen, charge loss."""

from __future__ import annotations

import numpy as np
import pytest

from mavlink_sim.battery import (
    PackSpec,
    PackState,
    ParallelCellLoss,
    ParasiticLoad,
    SeriesCellLoss,
    apply_fault,
    endurance,
    new_pack,
    step,
)
from mavlink_sim.battery.faults import ChargeLoss, Fault

from .conftest import discharge


def test_series_loss_raises_current_at_equal_power(flown_pack: PackState) -> None:
    """With one of 4 series cells bypassed the pack carries about 4/3 the current."""
    healthy = step(flown_pack, power_w=180.0, dt_s=0.1)
    faulty = step(apply_fault(flown_pack, SeriesCellLoss(group=2)), power_w=180.0, dt_s=0.1)
    assert faulty.current_a / healthy.current_a == pytest.approx(4.0 / 3.0, rel=0.03)


def test_series_loss_shortens_flight_by_about_one_in_s() -> None:
    """At a light load a lost series cell takes roughly 1/S of the time to cut-off."""
    pack = new_pack(PackSpec(), past_flights=40, rng=np.random.default_rng(9))
    healthy = endurance(pack, power_w=40.0, dt_s=5.0).time_s
    faulty = endurance(apply_fault(pack, SeriesCellLoss(group=0)), power_w=40.0, dt_s=5.0).time_s
    assert faulty / healthy == pytest.approx(3.0 / 4.0, abs=0.05)


def test_series_loss_hurts_more_at_heavy_load() -> None:
    """At 180 W the extra current also costs voltage headroom: the loss exceeds 1/S."""
    pack = new_pack(PackSpec(), past_flights=40, rng=np.random.default_rng(9))
    healthy = endurance(pack, power_w=180.0, dt_s=2.0).time_s
    faulty = endurance(apply_fault(pack, SeriesCellLoss(group=0)), power_w=180.0, dt_s=2.0).time_s
    assert faulty / healthy < 0.7


def test_bypassed_group_reads_zero_and_leaves_the_sum(flown_pack: PackState) -> None:
    """The failed cell reads 0 V; the pack voltage is the other three groups' sum."""
    faulty = step(apply_fault(flown_pack, SeriesCellLoss(group=1)), power_w=180.0, dt_s=0.1)
    assert faulty.cell_voltages_v[1] == 0.0
    assert faulty.voltage_v == pytest.approx(sum(faulty.cell_voltages_v))
    assert faulty.active_series == 3
    assert faulty.voltage_v / flown_pack.voltage_v == pytest.approx(0.75, abs=0.03)


def test_parallel_loss_loads_the_remaining_cells_of_that_group(flown_pack: PackState) -> None:
    """After one of 3 cells disconnects, its two neighbours drain ~1.5x faster than others."""
    faulty = apply_fault(flown_pack, ParallelCellLoss(group=3, cell=1))
    after = discharge(faulty, power_w=180.0, seconds=20.0)
    drawn = (np.array(faulty.qb_c) - np.array(after.qb_c)).reshape(4, 3)
    neighbours = drawn[3, [0, 2]].mean()
    others = drawn[:3].mean()
    assert neighbours / others == pytest.approx(1.5, rel=0.1)
    assert drawn[3, 1] == pytest.approx(0.0, abs=0.05)  # only self-discharge, in coulombs


def test_parallel_loss_drops_that_groups_capacity(flown_pack: PackState) -> None:
    """The group's capacity loses the disconnected cell's share; the pack's follows."""
    faulty = apply_fault(flown_pack, ParallelCellLoss(group=0, cell=0))
    lost_ah = flown_pack.bank.capacity_c[0] / 3600.0
    assert faulty.group_capacity_ah[0] == pytest.approx(flown_pack.group_capacity_ah[0] - lost_ah)
    assert faulty.capacity_ah < flown_pack.capacity_ah


def test_unseen_parasitic_load_is_missing_from_measured_current(flown_pack: PackState) -> None:
    """A 6 A parasitic draw the sensor does not see: measured current is 6 A below true."""
    faulty = apply_fault(flown_pack, ParasiticLoad(current_a=6.0, sensed=False))
    after = discharge(faulty, power_w=180.0, seconds=10.0)
    assert after.current_a - after.measured_current_a == pytest.approx(6.0)
    drawn = after.charge_drawn_ah - flown_pack.charge_drawn_ah
    counted = after.measured_charge_drawn_ah - flown_pack.measured_charge_drawn_ah
    assert drawn - counted == pytest.approx(6.0 * 10.0 / 3600.0, rel=1e-6)


def test_seen_parasitic_load_is_in_measured_current(flown_pack: PackState) -> None:
    """A parasitic draw upstream of nothing is measured like any other current."""
    faulty = apply_fault(flown_pack, ParasiticLoad(current_a=6.0, sensed=True))
    after = step(faulty, power_w=180.0, dt_s=0.1)
    assert after.measured_current_a == after.current_a
    assert after.current_a > 180.0 / after.voltage_v + 5.9


def test_parasitic_load_shortens_the_flight(aged_pack: PackState) -> None:
    """Drawing 4 A more at the same load power reaches cut-off sooner."""
    healthy = endurance(aged_pack, power_w=120.0, dt_s=2.0).time_s
    leaking = apply_fault(aged_pack, ParasiticLoad(current_a=4.0, sensed=False))
    assert endurance(leaking, power_w=120.0, dt_s=2.0).time_s < 0.85 * healthy


@pytest.mark.parametrize(
    "fault",
    [
        SeriesCellLoss(group=4),
        ParallelCellLoss(group=0, cell=3),
        ParallelCellLoss(group=-1, cell=0),
    ],
)
def test_faults_outside_the_pack_are_rejected(aged_pack: PackState, fault: Fault) -> None:
    """A group or cell index outside the layout raises ValueError."""
    with pytest.raises(ValueError):
        apply_fault(aged_pack, fault)


def test_the_same_cell_cannot_fail_twice(aged_pack: PackState) -> None:
    """Bypassing an already bypassed group raises ValueError."""
    once = apply_fault(aged_pack, SeriesCellLoss(group=0))
    with pytest.raises(ValueError):
        apply_fault(once, SeriesCellLoss(group=0))


def test_a_group_keeps_at_least_one_cell(aged_pack: PackState) -> None:
    """Disconnecting the last cell of a group would open the pack: ValueError."""
    state = apply_fault(aged_pack, ParallelCellLoss(group=1, cell=0))
    state = apply_fault(state, ParallelCellLoss(group=1, cell=1))
    with pytest.raises(ValueError):
        apply_fault(state, ParallelCellLoss(group=1, cell=2))


@pytest.mark.parametrize("current_a", [-1.0, 51.0, float("nan")])
def test_parasitic_current_must_be_plausible(current_a: float) -> None:
    """Parasitic currents outside 0..50 A raise ValueError."""
    with pytest.raises(ValueError):
        ParasiticLoad(current_a=current_a, sensed=False)


def test_a_charge_loss_steps_the_voltage_down_at_an_unchanged_wiring(flown_pack: PackState) -> None:
    """30 % of each cell's capacity gone: lower voltage, every group alike, nothing bypassed."""
    lost = apply_fault(flown_pack, ChargeLoss(fraction=0.3))
    assert lost.voltage_v < flown_pack.voltage_v - 0.2
    drops = np.subtract(flown_pack.cell_voltages_v, lost.cell_voltages_v)
    assert np.ptp(drops) < 0.05 and lost.wiring == flown_pack.wiring
    assert sum(lost.qb_c) < sum(flown_pack.qb_c)


def test_a_charge_loss_shortens_the_flight_by_about_its_share() -> None:
    """At a light load a 30 % charge loss from full takes about 30 % of the time to cut-off."""
    pack = new_pack(PackSpec(), past_flights=40, rng=np.random.default_rng(9))
    healthy = endurance(pack, power_w=40.0, dt_s=5.0).time_s
    faulty = endurance(apply_fault(pack, ChargeLoss(fraction=0.3)), power_w=40.0, dt_s=5.0).time_s
    assert faulty / healthy == pytest.approx(0.7, abs=0.05)


@pytest.mark.parametrize("fraction", [0.0, 1.0, -0.1, float("nan")])
def test_a_charge_loss_must_be_a_fraction(fraction: float) -> None:
    """Nothing lost, everything lost or not a number: ValueError."""
    with pytest.raises(ValueError):
        ChargeLoss(fraction=fraction)
