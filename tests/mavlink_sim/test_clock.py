"""The vehicle clock: sped up, but real time while holding."""

from __future__ import annotations

import pytest

from mavlink_sim.clock import SimClock


def test_speedup_scales_wall_time() -> None:
    """At 50x a wall second is 50 vehicle seconds."""
    assert SimClock(speedup=50).vehicle_dt_s(1.0, holding=False) == pytest.approx(50.0)


def test_holding_runs_in_real_time() -> None:
    """While holding, a wall second is a vehicle second at any speed-up."""
    assert SimClock(speedup=50).vehicle_dt_s(1.0, holding=True) == pytest.approx(1.0)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), 1e9])
def test_speedup_must_be_sensible(bad: float) -> None:
    """Zero, negative, NaN or absurd speed-ups are refused."""
    with pytest.raises(ValueError, match="speedup"):
        SimClock(speedup=bad)
