"""Which requests are refused, and with which reason."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gcs.link.messages import ReceivedRequest
from gcs.services.store import MissionRecord
from gcs.services.validate import check_fields, check_mission
from missions.items import Flavour
from missions.mavlink.identity import AGENT_COMPONENT_ID
from missions.mavlink.replan import ReplanReason
from missions.scenario import Scenario


@pytest.fixture
def good(default_scenario: Scenario) -> ReceivedRequest:
    lat, lon, alt = default_scenario.environment.to_geodetic(np.array([73.6, 42.5, 30.0]))
    return ReceivedRequest(
        system_id=1, component_id=AGENT_COMPONENT_ID, request_id=1, time_boot_ms=0,
        lat_deg=float(lat),
        lon_deg=float(lon), alt_amsl_m=float(alt), next_seq=5, remaining_distance_m=2000.0,
        remaining_distance_std_m=10.0, remaining_flight_time_s=600.0, remaining_flight_time_std_s=5.0,
        remaining_energy_wh=40.0, remaining_energy_std_wh=1.0, fault_type=1,
        fault_magnitude=1.0, wind_north_m_s=1.0, wind_east_m_s=2.0, speed_factor=1.0,
        parasitic_power_w=0.0)


def test_a_good_request_passes(good: ReceivedRequest, default_scenario: Scenario) -> None:
    """The reference request is not refused."""
    assert check_fields(good, env=default_scenario.environment,
                        params=default_scenario.vehicle.planner_params) is None


@pytest.mark.parametrize("change", [
    {"remaining_energy_wh": math.nan}, {"wind_east_m_s": math.inf},
    {"remaining_flight_time_s": -1.0}, {"remaining_distance_std_m": -0.1},
    {"speed_factor": 0.0}, {"speed_factor": 1.5}, {"parasitic_power_w": -5.0},
    {"fault_type": 9}, {"wind_north_m_s": 15.0}, {"lat_deg": 48.5}, {"alt_amsl_m": 2000.0},
], ids=lambda c: next(iter(c)) + "=" + str(next(iter(c.values()))))
def test_malformed_or_impossible_fields_are_bad_requests(
        good: ReceivedRequest, default_scenario: Scenario, change: dict[str, object]) -> None:
    """Non-finite, negative, out-of-range or physically impossible values: BAD_REQUEST,
    with a detail naming the field."""
    req = dataclasses.replace(good, **change)  # type: ignore[arg-type]
    refusal = check_fields(req, env=default_scenario.environment,
                           params=default_scenario.vehicle.planner_params)
    assert refusal is not None and refusal.reason is ReplanReason.BAD_REQUEST
    assert refusal.detail


def test_no_record_means_no_mission(good: ReceivedRequest) -> None:
    """A vehicle this GCS never uploaded to is refused NO_MISSION."""
    refusal = check_mission(good, None, scenario_name="default")
    assert refusal is not None and refusal.reason is ReplanReason.NO_MISSION


def test_next_seq_beyond_the_mission_is_a_bad_request(good: ReceivedRequest) -> None:
    """next_seq must name a row of the uploaded mission."""
    record = MissionRecord(system_id=1, flavour=Flavour.PX4, scenario="default", crc32=0,
                           waypoint_of_row=(None,) * 4, reached_before=(), kind="original")
    refusal = check_mission(good, record, scenario_name="default")
    assert refusal is not None and refusal.reason is ReplanReason.BAD_REQUEST
