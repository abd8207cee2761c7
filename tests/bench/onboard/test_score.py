"""The benchmark summary's JSON shape."""

from __future__ import annotations

from missions.scenario import FaultType
from bench.onboard.score import FlightOutcome, eod_within_tolerance, summarise


def test_summary_has_exactly_the_issue_keys() -> None:
    """faults per type with the listed keys, eod_error_s_by_age, fault_free, cycle_ms_median."""
    outcomes = [
        FlightOutcome(fault_type=FaultType.CELL_LOSS, past_flights=45, onset_s=100.0,
                      true_magnitude=1.0, detected_type=FaultType.CELL_LOSS, detected_s=103.0,
                      detected_magnitude=1.0, predicted_eod_s=900.0, predicted_at_s=160.0,
                      true_eod_s=950.0),
        FlightOutcome(fault_type=None, past_flights=80, false_alarm=False),
    ]
    summary = summarise(outcomes, cycle_ms=[0.3, 0.4])
    assert set(summary) == {"faults", "eod_error_s_by_age", "fault_free", "cycle_ms_median"}
    cell = summary["faults"]["cell_loss"]  # type: ignore[index]
    assert set(cell) == {"runs", "detected", "isolated_correctly", "detection_delay_s_median",
                         "magnitude_error_rel_median", "eod_error_s_median", "true_eod_s_median"}
    assert cell["detection_delay_s_median"] == 3.0 and cell["eod_error_s_median"] == 50.0
    assert summary["eod_error_s_by_age"] == {"40-49": 50.0}
    assert summary["fault_free"] == {"flights": 1, "false_alarms": 0}
    assert eod_within_tolerance(outcomes[0])
