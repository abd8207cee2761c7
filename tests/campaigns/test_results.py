"""Confidence intervals of the summaries."""

from __future__ import annotations

import math

from campaigns.results import t_mean, wilson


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
