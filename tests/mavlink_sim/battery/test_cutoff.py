"""Cut-off: the pack is exhausted when any cell in the circuit falls below 3.0 V under load."""

from __future__ import annotations

import numpy as np

from mavlink_sim.battery import PackSpec, PackState, new_pack, step


def run_to_cutoff(state: PackState, *, power_w: float, dt_s: float) -> list[PackState]:
    states = [state]
    while not states[-1].at_cutoff and len(states) < 100_000:
        states.append(step(states[-1], power_w=power_w, dt_s=dt_s))
    return states


def test_cutoff_flags_the_first_step_with_a_cell_below_3v() -> None:
    """at_cutoff turns on exactly when the weakest cell first reads below the cut-off."""
    pack = new_pack(PackSpec(), past_flights=80, rng=np.random.default_rng(3), initial_soc=0.4)
    states = run_to_cutoff(pack, power_w=180.0, dt_s=0.1)
    assert states[-1].at_cutoff
    assert states[-1].min_cell_v < 3.0
    assert all(s.min_cell_v >= 3.0 and not s.at_cutoff for s in states[:-1])


def test_cutoff_is_the_weakest_cell_not_the_average() -> None:
    """At cut-off the mean cell voltage is still above 3.0 V: one weak cell ends the flight."""
    pack = new_pack(PackSpec(), past_flights=80, rng=np.random.default_rng(3), initial_soc=0.4)
    last = run_to_cutoff(pack, power_w=180.0, dt_s=0.1)[-1]
    assert last.voltage_v / 4 > 3.0


def test_cutoff_stays_latched_when_the_load_is_removed() -> None:
    """Once exhausted, a rested pack whose voltage recovers is still at cut-off."""
    pack = new_pack(PackSpec(), past_flights=40, rng=np.random.default_rng(3), initial_soc=0.4)
    rested = run_to_cutoff(pack, power_w=180.0, dt_s=0.5)[-1]
    for _ in range(60):
        rested = step(rested, power_w=0.0, dt_s=1.0)
    assert rested.min_cell_v > 3.0
    assert rested.at_cutoff
