"""Endurance: time and energy left to cut-off at a constant power."""

from __future__ import annotations

import numpy as np
import pytest

from mavlink_sim.battery import PackSpec, PackState, endurance, new_pack, step

from .conftest import discharge


@pytest.fixture(scope="module")
def half_pack() -> PackState:
    return new_pack(PackSpec(), past_flights=60, rng=np.random.default_rng(4), initial_soc=0.5)


def test_one_second_steps_agree_with_fine_steps(half_pack: PackState) -> None:
    """The 1 s forward simulation lands within 0.5 % of a 0.05 s one."""
    fine = endurance(half_pack, power_w=180.0, dt_s=0.05).time_s
    assert endurance(half_pack, power_w=180.0, dt_s=1.0).time_s == pytest.approx(fine, rel=0.005)


def test_endurance_matches_flying_the_pack_to_cutoff(half_pack: PackState) -> None:
    """The predicted time is the time at which stepping the same pack reaches cut-off."""
    predicted = endurance(half_pack, power_w=150.0, dt_s=0.5).time_s
    state = half_pack
    while not state.at_cutoff:
        state = step(state, power_w=150.0, dt_s=0.5)
    assert state.time_s == pytest.approx(predicted, abs=0.5)


def test_energy_is_power_times_time(half_pack: PackState) -> None:
    """Up to cut-off the load gets its full power, so energy = power x time."""
    left = endurance(half_pack, power_w=160.0, dt_s=1.0)
    assert left.energy_wh == pytest.approx(160.0 * left.time_s / 3600.0, rel=1e-6)


def test_energy_left_shrinks_as_the_pack_is_flown(half_pack: PackState) -> None:
    """Two minutes of flight leave about two minutes less."""
    before = endurance(half_pack, power_w=180.0).time_s
    after = endurance(discharge(half_pack, power_w=180.0, seconds=120.0, dt_s=0.5),
                      power_w=180.0).time_s
    assert before - after == pytest.approx(120.0, abs=5.0)


def test_an_exhausted_pack_has_nothing_left(half_pack: PackState) -> None:
    """A pack already at cut-off reports zero time and energy."""
    state = half_pack
    while not state.at_cutoff:
        state = step(state, power_w=200.0, dt_s=1.0)
    left = endurance(state, power_w=50.0)
    assert (left.time_s, left.energy_wh, left.reached_cutoff) == (0.0, 0.0, True)


def test_horizon_stops_a_light_load_early(half_pack: PackState) -> None:
    """When max_time_s runs out first the result says cut-off was not reached."""
    left = endurance(half_pack, power_w=20.0, max_time_s=60.0)
    assert not left.reached_cutoff
    assert left.time_s == pytest.approx(60.0)
