"""Draws: reproducible from the seed, within the paper's ranges, flown as the scenario says."""

from __future__ import annotations

import math

from campaigns.draws import draw, scenario_for
from missions.scenario import FaultType
from missions.trajectory import mission_estimate


def test_same_seed_same_draw() -> None:
    """A draw is a function of its seed alone."""
    assert draw(17) == draw(17)
    assert draw(17) != draw(18)


def test_draws_stay_in_the_papers_ranges() -> None:
    """Age 40-80, wind 1.5-3.5 N from anywhere, onset 50-400 s, magnitudes per fault type."""
    draws = [draw(s) for s in range(300)]
    for d in draws:
        assert 40 <= d.past_flights <= 80
        assert 1.5 <= d.wind_force_n <= 3.5 and 0 <= d.wind_from_deg < 360
        assert 50 <= d.fault_onset_s <= 400
        if d.fault_type is FaultType.CELL_LOSS:
            assert d.fault_magnitude == 1 and d.fault_arrangement in ("series", "parallel")
        elif d.fault_type is FaultType.PARASITIC_LOAD:
            assert 2 <= d.fault_magnitude <= 10
        else:
            assert 0.1 <= d.fault_magnitude <= 0.4
    assert {d.fault_kind for d in draws} == {"cell_loss_series", "cell_loss_parallel",
                                             "parasitic_sensed", "parasitic_unsensed",
                                             "speed_loss"}
    assert {(d.trajectory, d.direction) for d in draws} == {
        (t, r) for t in ("loop_a", "loop_b", "loop_c") for r in ("clockwise", "counter_clockwise")}


def test_scenario_of_a_draw_takes_19_to_22_minutes() -> None:
    """Every loop in either direction is a 19-22 min trajectory, with the draw's fault and wind."""
    for seed in range(12):
        d = draw(seed)
        sc = scenario_for(d)
        assert 19 * 60 <= mission_estimate(sc).time_s <= 22 * 60
        assert sc.fault == d.fault() and math.isclose(sc.wind.force_n, d.wind_force_n)
        assert sc.vehicle.past_flights == d.past_flights
