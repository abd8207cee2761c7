"""The risk study's summaries: the margin chosen and the table."""

from __future__ import annotations

import math

from campaigns.risk import RiskPoint, choose_margin, risk_table


def _point(margin: float, safe: int, n: int = 100) -> RiskPoint:
    return RiskPoint(margin_frac=margin, flights=n, safe=safe, safe_rate=safe / n,
                     safe_low=0.0, safe_high=1.0, reward_mean=40.0, reward_low=39.0,
                     reward_high=41.0)


POINTS = [_point(0.24, 100), _point(math.nan, 100), _point(0.08, 97), _point(0.16, 100)]


def test_the_smallest_margin_as_safe_as_rtl_is_chosen() -> None:
    """0.08 falls short of rtl's 100/100; 0.16 and 0.24 match it: 0.16."""
    assert choose_margin(POINTS) == 0.16


def test_risk_table_lists_rtl_then_margins_in_order() -> None:
    """The reference row first, then 0.08, 0.16, 0.24."""
    rows = risk_table(POINTS).splitlines()[2:]
    assert [r.split(" | ")[0] for r in rows] == ["| rtl (reference)", "| 0.08", "| 0.16", "| 0.24"]
