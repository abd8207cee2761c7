"""SimConfig: where each of several vehicles goes live (--start-at with --stagger)."""

from __future__ import annotations

import pytest

from mavlink_sim.config import SimConfig
from missions.scenario import Scenario


def test_stagger_starts_vehicle_n_earlier_in_its_flight(default_scenario: Scenario) -> None:
    """Vehicle N goes live (N-1) * stagger s before start_at, never before take-off."""
    config = SimConfig(scenario=default_scenario, vehicles=4, start_at_s=1.0, stagger_s=0.4)
    assert [config.start_at_for(n) for n in (1, 2, 3, 4)] == pytest.approx([1.0, 0.6, 0.2, 0.0])


def test_without_start_at_nothing_is_fast_forwarded(default_scenario: Scenario) -> None:
    """No --start-at: every vehicle starts on the ground."""
    assert SimConfig(scenario=default_scenario, vehicles=3).start_at_for(3) is None


@pytest.mark.parametrize("changes", [{"stagger_s": -1.0, "start_at_s": 100.0},
                                     {"stagger_s": float("nan"), "start_at_s": 100.0},
                                     {"stagger_s": 0.5}])
def test_bad_stagger_is_refused(default_scenario: Scenario, changes: dict[str, float]) -> None:
    """Negative or NaN stagger, or a stagger without start_at: ValueError (exit 2 in the CLI)."""
    with pytest.raises(ValueError, match="stagger"):
        SimConfig(scenario=default_scenario, vehicles=2, **changes)  # type: ignore[arg-type]
