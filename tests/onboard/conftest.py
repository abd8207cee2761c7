"""Flights shared by the onboard tests: the default mission flown by bench/onboard/flights.py."""

from __future__ import annotations

import pytest

from bench.onboard.flights import FlightRecord, FlightSpec, InjectedFault, fly
from missions.scenario import FaultType

FAULTS = {
    "series_cell_loss": InjectedFault(type=FaultType.CELL_LOSS, onset_s=207.0, magnitude=1.0,
                                      arrangement="series", group=1),
    "parallel_cell_loss": InjectedFault(type=FaultType.CELL_LOSS, onset_s=300.0, magnitude=1.0,
                                        arrangement="parallel", group=2, cell=1),
    "sensed_parasitic": InjectedFault(type=FaultType.PARASITIC_LOAD, onset_s=250.0, magnitude=4.0,
                                      sensed=True),
    "unsensed_parasitic": InjectedFault(type=FaultType.PARASITIC_LOAD, onset_s=250.0,
                                        magnitude=3.0, sensed=False),
    "speed_loss": InjectedFault(type=FaultType.SPEED_LOSS, onset_s=293.0, magnitude=0.2),
}


@pytest.fixture(scope="session")
def faulty_flights() -> dict[str, FlightRecord]:
    """One flight per fault kind: 60 past flights, 2.5 N wind, sensor noise."""
    return {name: fly(FlightSpec(seed=3 + k, past_flights=60, wind_force_n=2.5, fault=fault))
            for k, (name, fault) in enumerate(FAULTS.items())}


@pytest.fixture(scope="session")
def fault_free_flights() -> list[FlightRecord]:
    """Whole missions at 80 past flights in a 3.5 N wind from three directions."""
    return [fly(FlightSpec(seed=40 + k, past_flights=80, wind_force_n=3.5,
                           wind_from_deg=120.0 * k), to_cutoff=False)
            for k in range(3)]
