"""Shared test helpers: comparisons that treat NaN as equal to NaN."""

from __future__ import annotations

import math
from pathlib import Path

from missions.formats.document import PlanDocument, same_item

DATA = Path(__file__).resolve().parents[2] / "data" / "missions"


def assert_same_items(a: PlanDocument, b: PlanDocument) -> None:
    assert len(a.items) == len(b.items)
    for k, (p, q) in enumerate(zip(a.items, b.items, strict=True)):
        assert same_item(p, q), f"item {k}: {p} != {q}"


def assert_same_document(a: PlanDocument, b: PlanDocument) -> None:
    """Everything but item_extras/plan_extras (QGC-only keys), and the home."""
    assert_same_items(a, b)
    assert a.home == b.home
    assert a.flavour == b.flavour
    assert a.fence == b.fence
    assert a.rally == b.rally
    assert a.cruise_speed_m_s == b.cruise_speed_m_s
    assert a.hover_speed_m_s == b.hover_speed_m_s


def json_equal(a: object, b: object) -> bool:
    """JSON value equality where 15 == 15.0 and NaN never appears (it is null in files)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(json_equal(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(json_equal(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        return math.isnan(b)
    return type(a) is type(b) or {type(a), type(b)} <= {int, float} if a == b else False
