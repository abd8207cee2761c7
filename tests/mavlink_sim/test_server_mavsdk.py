"""MAVSDK-Python 4 (a real third-party client) against the live simulator over UDP."""

from __future__ import annotations

import asyncio
import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from missions.scenario import Scenario
from mavlink_sim.config import SimConfig
from mavlink_sim.vehicle.records import FlightMode
from tests.mavlink_sim.live import SimThread, free_udp_port

mavsdk = pytest.importorskip("mavsdk.asyncio")
from mavsdk.asyncio.plugins import action, mission, telemetry  # noqa: E402

pytestmark = pytest.mark.integration
NAN = math.nan


@pytest.fixture
def sim_port(default_scenario: Scenario) -> Iterator[tuple[SimThread, int]]:
    port = free_udp_port()
    config = SimConfig(scenario=default_scenario, speedup=5.0, autostart=True, gcs_port=port,
                       companion_port=free_udp_port())
    with SimThread(config) as sim:
        yield sim, port


async def _first(stream: Any, timeout_s: float = 5.0, condition: Any = None) -> Any:
    async def pick() -> Any:
        async for value in stream:
            if condition is None or condition(value):
                return value
        return None
    return await asyncio.wait_for(pick(), timeout_s)


async def _connect(sdk: Any, port: int) -> Any:
    await sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
    system = await sdk.first_autopilot(timeout_s=5.0)
    assert system is not None
    return system


def _item(lat: float, lon: float) -> Any:
    return mission.MissionItem(
        latitude_deg=lat, longitude_deg=lon, relative_altitude_m=30.0, speed_m_s=NAN,
        is_fly_through=True, gimbal_pitch_deg=NAN, gimbal_yaw_deg=NAN,
        camera_action=mission.MissionItem.CameraAction.NONE, loiter_time_s=NAN,
        camera_photo_interval_s=NAN, acceptance_radius_m=NAN, yaw_deg=NAN,
        camera_photo_distance_m=NAN, vehicle_action=mission.MissionItem.VehicleAction.NONE)


def test_mavsdk_reads_telemetry_and_holds(sim_port: tuple[SimThread, int]) -> None:
    """MAVSDK connects, reads position, battery and flight mode, and action.hold() holds."""
    sim, port = sim_port

    async def run() -> tuple[Any, Any, Any, Any]:
        config = mavsdk.Configuration.create_with_component_type(
            mavsdk.ComponentType.GROUND_STATION)
        async with mavsdk.Mavsdk(config) as sdk:
            system = await _connect(sdk, port)
            tel = telemetry.TelemetryAsync(system)
            position = await _first(tel.subscribe_position())
            battery = await _first(tel.subscribe_battery())
            mode = await _first(tel.subscribe_flight_mode())
            await action.ActionAsync(system).hold()
            held = await _first(tel.subscribe_flight_mode(),
                                condition=lambda m: m == telemetry.FlightMode.HOLD)
            return position, battery, mode, held

    position, battery, mode, held = asyncio.run(asyncio.wait_for(run(), 30))
    lat, lon, _ = sim.config.scenario.environment.to_geodetic(
        np.array(sim.vehicle_endpoint.vehicle.world.home_enu_m))
    assert position.latitude_deg == pytest.approx(lat, abs=0.01)
    assert battery.voltage_v > 12.0 and 0 < battery.remaining_percent <= 100
    assert mode in (telemetry.FlightMode.MISSION, telemetry.FlightMode.HOLD)
    assert held == telemetry.FlightMode.HOLD
    assert sim.call(lambda: sim.vehicle_endpoint.vehicle.mode) is FlightMode.HOLD


def test_mavsdk_uploads_downloads_and_clears_a_mission(sim_port: tuple[SimThread, int]) -> None:
    """Mission plugin: upload 4 waypoints, download them back, clear."""
    sim, port = sim_port
    env = sim.config.scenario.environment
    points = [env.to_geodetic(env.waypoint(w).enu_m) for w in ("W46", "W44", "W47", "W48")]

    async def run() -> tuple[list[Any], int]:
        config = mavsdk.Configuration.create_with_component_type(
            mavsdk.ComponentType.GROUND_STATION)
        async with mavsdk.Mavsdk(config) as sdk:
            system = await _connect(sdk, port)
            plugin = mission.MissionAsync(system)
            await plugin.upload_mission(mission.MissionPlan(
                mission_items=[_item(float(p[0]), float(p[1])) for p in points]))
            stored = sim.call(lambda: len(sim.vehicle_endpoint.vehicle.rows))
            plan = await plugin.download_mission()
            await plugin.clear_mission()
            return list(plan.mission_items), stored

    items, stored = asyncio.run(asyncio.wait_for(run(), 30))
    assert stored == 4
    assert [(round(i.latitude_deg, 6), round(i.longitude_deg, 6)) for i in items] == [
        (round(float(p[0]), 6), round(float(p[1]), 6)) for p in points]
    assert sim.call(lambda: sim.vehicle_endpoint.missions.stored(0)) == ()
