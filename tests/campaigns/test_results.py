"""Confidence intervals of the summaries."""

from __future__ import annotations

import math

from campaigns.cosim import FlightResult
from campaigns.draws import draw
from campaigns.policies import CampaignPolicy
from campaigns.results import (
    failure_rows, fault_table, paired_rows, summary_rows, t_mean, wilson,
)


def test_wilson_matches_the_textbook_value() -> None:
    """8 of 10: 0.8 in [0.490, 0.943] at 95 %."""
    w = wilson(8, 10)
    assert w.value == 0.8
    assert math.isclose(w.low, 0.4902, abs_tol=1e-3) and math.isclose(w.high, 0.9433, abs_tol=1e-3)


def test_wilson_stays_inside_zero_one_at_the_extremes() -> None:
    """All safe still leaves room below 1; none safe room above 0."""
    assert wilson(20, 20).low < 1.0 == wilson(20, 20).high
    assert wilson(0, 20).high > 0.0 == wilson(0, 20).low


def test_t_interval_covers_the_mean() -> None:
    """Mean 2 of 1, 2, 3 with half-width t(0.975, 2) * 1 / sqrt(3)."""
    t = t_mean([1.0, 2.0, 3.0])
    assert t.value == 2.0
    assert math.isclose(t.high - t.value, 4.302652729 / math.sqrt(3), rel_tol=1e-6)


def _flight(seed: int, policy: str, *, result: str, reason: str, reward: float) -> FlightResult:
    return FlightResult(
        draw=draw(seed), policy=CampaignPolicy(policy), result=result, reason=reason,
        flight_time_s=600.0, margin_s=60.0, waypoints=(), reward=reward, original_reward=60.0,
        detected_s=math.nan, detected="", decisions=(), replans=0, plan_reward=math.nan,
        plan_waypoints=())


SAFE, CUT = ("landed_at_base", "landed 1.0 m from base"), \
    ("failed", "battery cut-off: a cell fell below 2.50 V")


def test_fault_table_has_a_row_per_fault_with_each_policys_interval() -> None:
    """Four draws, replan and rtl: the 'all' row counts 4 and shows 3/4 safe for replan."""
    results = []
    for seed in range(4):
        res, why = CUT if seed == 0 else SAFE
        results += [_flight(seed, "replan", result=res, reason=why, reward=50.0),
                    _flight(seed, "rtl", result=SAFE[0], reason=SAFE[1], reward=10.0)]
    table = fault_table(summary_rows(results), paired_rows(results, "replan", "rtl"))
    lines = table.splitlines()
    kinds = {r.draw.fault_kind for r in results}
    assert len(lines) == 2 + 1 + len(kinds)
    assert lines[2].startswith("| all | 4 | 0.750 [") and "+40.0" in lines[2]
    assert lines[2].endswith("| 0 / 1 |")


def test_failures_are_counted_by_cause() -> None:
    """A cut-off and a collision under replan; rtl all home."""
    results = [
        _flight(0, "replan", result=CUT[0], reason=CUT[1], reward=0.0),
        _flight(1, "replan", result="failed", reason="collision: entered inflated obstacle B09",
                reward=0.0),
        _flight(0, "rtl", result=SAFE[0], reason=SAFE[1], reward=5.0),
    ]
    assert failure_rows(results) == [
        {"policy": "replan", "flights": 2, "unsafe": 2, "collision": 1, "cutoff": 1},
        {"policy": "rtl", "flights": 1, "unsafe": 0}]
