"""LEG_BUDGETS chunks assemble into one mission's budgets; every chunk is acknowledged."""

from __future__ import annotations

from typing import Any

import pytest

from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID
from onboard.link.budgets import BudgetsAssembler
from tests.onboard.integration.wire import wire


def _chunk(crc: int, total: int, start: int, times: list[float]) -> Any:
    n = len(times)
    pad = [0.0] * (20 - n)
    return wire(lambda m: m.leg_budgets_encode(1, AGENT_COMPONENT_ID, crc, total, start, n, 0.08,
                                               times + pad, [t / 100 for t in times] + pad),
                system=GCS_SYSTEM_ID, component=GCS_COMPONENT_ID)


def test_chunks_in_any_order_complete_once() -> None:
    """The second of two chunks completes the budgets; a repeat does not complete them again."""
    a = BudgetsAssembler()
    ack, done = a.on_chunk(_chunk(7, 25, 20, [1.0] * 5))
    assert (ack.next_leg_index, done) == (0, None)
    ack, done = a.on_chunk(_chunk(7, 25, 0, [2.0] * 20))
    assert ack.next_leg_index == 25 and done is not None
    assert len(done.legs) == 25 and done.legs[0].time_s == 2.0 and done.legs[24].time_s == 1.0
    assert done.margin_frac == pytest.approx(0.08) and done.mission_crc32 == 7
    _, again = a.on_chunk(_chunk(7, 25, 0, [2.0] * 20))
    assert again is None


def test_ack_names_the_first_missing_leg() -> None:
    """After legs 0-19 of 45 the ACK asks for leg 20 (the GCS resends from there)."""
    a = BudgetsAssembler()
    ack, _ = a.on_chunk(_chunk(9, 45, 0, [1.0] * 20))
    assert (ack.mission_crc32, ack.total_legs, ack.next_leg_index) == (9, 45, 20)


def test_a_new_mission_starts_over() -> None:
    """Chunks with another CRC drop what was collected for the old mission."""
    a = BudgetsAssembler()
    a.on_chunk(_chunk(1, 2, 0, [1.0]))
    ack, done = a.on_chunk(_chunk(2, 2, 1, [1.0]))
    assert ack.next_leg_index == 0 and done is None
