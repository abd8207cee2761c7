"""The round-trip estimator (RFC 6298) with measurements given as numbers: no clock."""

from __future__ import annotations

import math

import pytest

from missions.mavlink.rtt import RttEstimate, RttSettings, transfer_budget_s, transfer_time_s


def test_before_any_measurement_the_timeout_is_the_initial_one() -> None:
    """Nothing measured: the initial 1 s, and that is also the round-trip guess."""
    est = RttEstimate()
    assert (est.measured, est.rto_s, est.round_trip_s) == (False, 1.0, 1.0)


def test_the_first_measurement_sets_srtt_and_half_of_it_as_deviation() -> None:
    """R = 0.4 s: SRTT 0.4, RTTVAR 0.2, RTO 0.4 + 4 * 0.2 = 1.2 s."""
    est = RttEstimate().sampled(0.4)
    assert (est.srtt_s, est.rttvar_s) == (0.4, 0.2)
    assert est.rto_s == pytest.approx(1.2)


def test_a_later_measurement_moves_srtt_by_an_eighth_and_rttvar_by_a_quarter() -> None:
    """0.4 then 0.8: RTTVAR 0.75 * 0.2 + 0.25 * 0.4 = 0.25, SRTT 0.875 * 0.4 + 0.125 * 0.8."""
    est = RttEstimate().sampled(0.4).sampled(0.8)
    assert est.rttvar_s == pytest.approx(0.25)
    assert est.srtt_s == pytest.approx(0.45)


def test_a_steady_link_converges_to_its_round_trip() -> None:
    """Many equal measurements: SRTT is the round trip, the deviation decays towards 0."""
    est = RttEstimate()
    for _ in range(100):
        est = est.sampled(0.6)
    assert est.srtt_s == pytest.approx(0.6)
    assert est.rto_s == pytest.approx(0.6 + est.settings.granularity_s, abs=1e-6)


def test_the_timeout_never_goes_below_its_floor() -> None:
    """A loopback round trip of 1 ms (1 ms + G = 11 ms) still waits a 50 ms min_rto_s."""
    est = RttEstimate(settings=RttSettings(min_rto_s=0.05))
    for _ in range(100):
        est = est.sampled(0.001)
    assert est.rto_s == 0.05


def test_a_timeout_doubles_the_wait() -> None:
    """After one timeout the 1.2 s wait becomes 2.4 s."""
    assert RttEstimate().sampled(0.4).backed_off().rto_s == pytest.approx(2.4)


def test_backing_off_stops_at_the_ceiling() -> None:
    """However many timeouts, the wait stays at max_rto_s (3 s)."""
    est = RttEstimate()
    for _ in range(50):
        est = est.backed_off()
    assert est.rto_s == 3.0 and est.backoffs == 2


def test_backing_off_doubles_at_most_max_backoffs_times() -> None:
    """A 0.1 s timeout backed off ten times waits 0.4 s: two doublings."""
    est = RttEstimate().sampled(0.02)
    base_s = est.rto_s
    for _ in range(10):
        est = est.backed_off()
    assert est.rto_s == pytest.approx(4 * base_s)


def test_a_measurement_after_timeouts_ends_the_back_off() -> None:
    """Backed off twice, then a valid measurement: the wait is SRTT + 4 RTTVAR again."""
    est = RttEstimate().sampled(0.1).backed_off().backed_off().sampled(0.1)
    assert est.backoffs == 0
    assert est.rto_s == pytest.approx(est.srtt_s + 4 * est.rttvar_s)


def test_settling_ends_the_back_off_and_keeps_srtt() -> None:
    """Backed off, then settled: the wait is the unbacked-off one again, SRTT unchanged."""
    est = RttEstimate().sampled(0.1)
    again = est.backed_off().settled()
    assert again.backoffs == 0 and again.srtt_s == est.srtt_s and again.rto_s == est.base_rto_s


def test_an_impossible_measurement_is_ignored() -> None:
    """A negative or non-finite round trip changes nothing."""
    est = RttEstimate().sampled(0.3)
    assert est.sampled(-1.0) == est and est.sampled(math.nan) == est


def test_settings_refuse_an_initial_timeout_outside_the_bounds() -> None:
    """initial_rto_s above max_rto_s is refused, naming the fields."""
    with pytest.raises(ValueError, match="initial_rto_s"):
        RttSettings(initial_rto_s=5.0, max_rto_s=3.0)


def test_transfer_time_counts_two_round_trips_per_item_and_four_more() -> None:
    """40 items at 0.5 s: (2 * 40 + 4) * 0.5 = 42 s."""
    assert transfer_time_s(40, 0.5) == pytest.approx(42.0)


def test_transfer_budget_is_the_floor_plus_twice_the_transfer_time() -> None:
    """40 items at 0.5 s with a 10 s floor: 10 + 2 * 42 = 94 s."""
    assert transfer_budget_s(40, 0.5, floor_s=10.0) == pytest.approx(94.0)


def test_an_unknown_round_trip_adds_nothing_to_the_budget() -> None:
    """Not measured (nan): only the floor."""
    assert transfer_budget_s(40, math.nan, floor_s=10.0) == 10.0
