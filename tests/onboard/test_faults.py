"""Fault detection and isolation on flights of the default mission (bench driver, sim battery)."""

from __future__ import annotations

import pytest

from bench.bench_onboard import FlightRecord
from missions.scenario import FaultType
from tests.onboard.conftest import FAULTS


@pytest.mark.parametrize("name", list(FAULTS))
def test_each_fault_is_isolated_within_30_s(name: str,
                                            faulty_flights: dict[str, FlightRecord]) -> None:
    """The first fault reported is the injected type, within 30 s of vehicle time of onset."""
    record, fault = faulty_flights[name], FAULTS[name]
    assert record.detections, f"{name}: nothing detected"
    first = record.detections[0]
    assert first.type is fault.type
    assert 0.0 <= first.detected_s - fault.onset_s <= 30.0
    assert abs(first.onset_s - fault.onset_s) <= 15.0


@pytest.mark.parametrize("name", list(FAULTS))
def test_only_the_injected_fault_is_reported(name: str,
                                             faulty_flights: dict[str, FlightRecord]) -> None:
    """No second, different fault fires in the minute after the onset (isolation)."""
    assert len(faulty_flights[name].detections) == 1


def test_cell_loss_arrangement_and_group_are_isolated(
        faulty_flights: dict[str, FlightRecord]) -> None:
    """Series and parallel losses are told apart and pinned on the right group."""
    series = faulty_flights["series_cell_loss"].detections[0]
    parallel = faulty_flights["parallel_cell_loss"].detections[0]
    assert (series.arrangement, series.group, series.magnitude) == ("series", 1, 1.0)
    assert (parallel.arrangement, parallel.group, parallel.magnitude) == ("parallel", 2, 1.0)


@pytest.mark.parametrize("name,tolerance", [("sensed_parasitic", 0.15),
                                            ("unsensed_parasitic", 0.35), ("speed_loss", 0.15)])
def test_magnitude_estimates(name: str, tolerance: float,
                             faulty_flights: dict[str, FlightRecord]) -> None:
    """Amperes of a parasitic draw (sensed or not) and the fraction of speed lost."""
    got = faulty_flights[name].detections[0].magnitude
    want = FAULTS[name].magnitude
    assert abs(got - want) <= tolerance * want


def test_parasitic_sensing_is_isolated(faulty_flights: dict[str, FlightRecord]) -> None:
    """A draw the current sensor sees is told from one upstream of it."""
    assert faulty_flights["sensed_parasitic"].detections[0].sensed
    assert not faulty_flights["unsensed_parasitic"].detections[0].sensed


def test_no_false_alarm_on_fault_free_flights(fault_free_flights: list[FlightRecord]) -> None:
    """80 past flights, 3.5 N wind, sensor noise: no fault flag and no policy trigger."""
    for record in fault_free_flights:
        assert record.detections == []
        assert record.triggers == []
        assert record.mission_end_s > 1000.0
