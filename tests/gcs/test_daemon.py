"""GcsDaemon end to end on loopback: a fake vehicle (MissionServer) and a fake agent."""

from __future__ import annotations

import asyncio
import dataclasses
import math
import random
import socket
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from gcs.daemon import GcsDaemon
from gcs.link.messages import ReceivedRequest
from gcs.link.transfers import Target
from gcs.services.original import prepare
from gcs.services.preflight import preflight, wait_for_vehicle
from gcs.services.situation import PlanSettings
from gcs.services.store import MissionStore
from missions.geo import geodetic_to_enu
from missions.items import Flavour, ItemRow, f32, mission_to_rows, rows_crc32, same_mission
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.replan import ReplanReason, ReplanState
from missions.mavlink.statustext import Severity
from missions.plan_items import original_mission, plan_to_mission
from missions.scenario import Scenario
from missions.trajectory import environment_nodes
from tests.gcs.fakes import (
    FakeAgent,
    FakeGroundStation,
    FakeVehicle,
    endpoints,
    free_udp_port,
    make_daemon,
    process_pool,  # noqa: F401  (fixture)
    serving,
    wait_until,
)

pytestmark = pytest.mark.integration


def hover_request(scenario: Scenario, *, system_id: int = 1, request_id: int = 1,
                  next_seq: int, **changes: object) -> ReceivedRequest:
    """The default scenario's one-shot replan point, as the agent would report it."""
    point = scenario.replan_point
    assert point is not None
    lat, lon, alt = scenario.environment.to_geodetic(
        np.array([point.east_m, point.north_m, point.alt_m]))
    cond = scenario.wind.condition(scenario.vehicle.planner_params)
    req = ReceivedRequest(
        system_id=system_id, component_id=AGENT_COMPONENT_ID, request_id=request_id,
        time_boot_ms=217_000,
        lat_deg=float(lat), lon_deg=float(lon), alt_amsl_m=float(alt), next_seq=next_seq,
        remaining_distance_m=point.limits.distance_m, remaining_distance_std_m=50.0,
        remaining_flight_time_s=point.limits.time_s, remaining_flight_time_std_s=20.0,
        remaining_energy_wh=point.limits.energy_wh, remaining_energy_std_wh=1.0,
        fault_type=1, fault_magnitude=1.0, wind_north_m_s=cond.wind_north_m_s,
        wind_east_m_s=cond.wind_east_m_s, speed_factor=1.0, parasitic_power_w=0.0)
    return dataclasses.replace(req, **changes)  # type: ignore[arg-type]


def seq_after(scenario: Scenario, flavour: Flavour, waypoint_index: int) -> int:
    """The row seq just after the given original waypoint (what the agent reports as next)."""
    owners = prepare(original_mission(scenario), scenario, flavour).waypoint_of_row
    return owners.index(scenario.waypoint_ids[waypoint_index - 1]) + 1


async def upload_original(daemon: GcsDaemon, scenario: Scenario, *, system_id: int,
                          flavour: Flavour, store: MissionStore) -> None:
    await wait_for_vehicle(daemon.registry, system_id, timeout_s=3.0)
    prepared = prepare(original_mission(scenario), scenario, flavour)
    await preflight(daemon.router, registry=daemon.registry, store=store, prepared=prepared,
                    scenario_name=scenario.name, system_id=system_id, flavour=flavour,
                    target=Target(system_id=system_id, component_id=1, source_system=GCS_SYSTEM_ID,
                                  source_component=GCS_COMPONENT_ID, flavour=flavour),
                    margin_frac=0.08)


def expected_rows(scenario: Scenario, req: ReceivedRequest, route_ids: tuple[str, ...],
                  visited: int, flavour: Flavour) -> list[ItemRow]:
    env = scenario.environment
    # The daemon sees the request as the wire carries it (degE7, float32 altitude).
    wire = [round(req.lat_deg * 1e7) / 1e7, round(req.lon_deg * 1e7) / 1e7, f32(req.alt_amsl_m)]
    hover = geodetic_to_enu(env.origin, np.array(wire))
    nodes = environment_nodes(env, extra={"START": hover},
                              exclude=frozenset(scenario.waypoint_ids[:visited]))
    planned = plan_to_mission(env=env, nodes=nodes, route_ids=list(route_ids),
                              default_dwell_s=scenario.replanning.dwell_s)
    return mission_to_rows(planned.mission, flavour)


@pytest.mark.parametrize("flavour", [Flavour.PX4, Flavour.ARDUPILOT])
def test_request_ends_with_the_plan_on_the_vehicle(
        default_scenario: Scenario, process_pool: ProcessPoolExecutor,  # noqa: F811
        tmp_path: Path, flavour: Flavour) -> None:
    """After a request, the vehicle holds plan_to_mission of the plan, item for item (ArduPilot:
    home at seq 0), and the agent hears RECEIVED, PLANNING and UPLOADED with count and CRC32."""
    port = free_udp_port()
    vehicle, agent = FakeVehicle(port, flavour=flavour), FakeAgent(port)
    store = MissionStore(tmp_path)
    req = hover_request(default_scenario, next_seq=seq_after(default_scenario, flavour, 3))

    async def scenario_run() -> None:
        daemon = make_daemon(default_scenario, port=port, executor=process_pool, store=store)
        async with serving(daemon):
            await upload_original(daemon, default_scenario, system_id=1, flavour=flavour,
                                  store=store)
            agent.request(req)
            assert await wait_until(lambda: agent.final_for(1) is not None, timeout_s=6.0)
            result = daemon.replanner.last[1]
        final = agent.final_for(1)
        assert final is not None
        assert final.msg.state == ReplanState.UPLOADED, final.msg
        stored = vehicle.stored()
        want = expected_rows(default_scenario, req, result.route_ids, 3, flavour)
        assert len(stored) == len(want) == final.msg.item_count
        assert same_mission(stored, want, flavour)
        assert final.msg.mission_crc32 == result.crc32 == rows_crc32(stored, flavour)
        assert math.isclose(final.msg.reward, result.reward, rel_tol=1e-6)
        states = [h.msg.state for h in agent.statuses_for(1)]
        assert states[:2] == [ReplanState.RECEIVED, ReplanState.PLANNING]
        if flavour is Flavour.ARDUPILOT:
            assert stored[0].frame == 0 and stored[1].command == 16

    with endpoints(vehicle, agent):
        asyncio.run(scenario_run())


def test_the_planning_status_announces_the_plan_being_uploaded(
        default_scenario: Scenario, process_pool: ProcessPoolExecutor,  # noqa: F811
        tmp_path: Path) -> None:
    """Before UPLOADED, a PLANNING status carries the item count of the plan being uploaded
    (the agent sizes its wait by it); the first PLANNING, before the plan exists, carries 0."""
    port = free_udp_port()
    vehicle, agent = FakeVehicle(port, flavour=Flavour.PX4), FakeAgent(port)
    store = MissionStore(tmp_path)
    req = hover_request(default_scenario, next_seq=seq_after(default_scenario, Flavour.PX4, 3))

    async def scenario_run() -> None:
        daemon = make_daemon(default_scenario, port=port, executor=process_pool, store=store)
        async with serving(daemon):
            await upload_original(daemon, default_scenario, system_id=1, flavour=Flavour.PX4,
                                  store=store)
            agent.request(req)
            assert await wait_until(lambda: agent.final_for(1) is not None, timeout_s=6.0)
        final = agent.final_for(1)
        assert final is not None and final.msg.state == ReplanState.UPLOADED
        planning = [h.msg.item_count for h in agent.statuses_for(1)
                    if h.msg.state == ReplanState.PLANNING]
        assert planning[0] == 0 and final.msg.item_count in planning
        assert set(planning) == {0, final.msg.item_count}

    with endpoints(vehicle, agent):
        asyncio.run(scenario_run())


def test_a_garbage_burst_at_the_daemon_delays_no_request_past_its_deadline(
        default_scenario: Scenario, process_pool: ProcessPoolExecutor,  # noqa: F811
        tmp_path: Path) -> None:
    """100 random 60 KB datagrams at the daemon's port, then a request: its first status comes
    within the planning deadline + 1 s and the plan is uploaded (each datagram is parsed on
    its own, so the good frames do not queue behind the junk)."""
    port = free_udp_port()
    vehicle, agent = FakeVehicle(port, flavour=Flavour.PX4), FakeAgent(port)
    store = MissionStore(tmp_path)
    req = hover_request(default_scenario, next_seq=seq_after(default_scenario, Flavour.PX4, 3))
    rng = random.Random(7)
    junk = [bytes(rng.getrandbits(8) for _ in range(60_000)) for _ in range(4)]

    async def scenario_run() -> None:
        daemon = make_daemon(default_scenario, port=port, executor=process_pool, store=store)
        async with serving(daemon):
            await upload_original(daemon, default_scenario, system_id=1, flavour=Flavour.PX4,
                                  store=store)
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as flood:
                for k in range(100):
                    flood.sendto(junk[k % 4], ("127.0.0.1", port))
            sent_s = agent.request(req)
            assert await wait_until(lambda: agent.final_for(1) is not None, timeout_s=8.0)
        statuses = agent.statuses_for(1)
        assert statuses[0].at_s - sent_s <= PlanSettings().deadline_s + 1.0
        final = agent.final_for(1)
        assert final is not None and final.msg.state == ReplanState.UPLOADED

    with endpoints(vehicle, agent):
        asyncio.run(scenario_run())


def test_an_upload_is_told_to_the_operator_in_statustext(
        default_scenario: Scenario, process_pool: ProcessPoolExecutor,  # noqa: F811
        tmp_path: Path) -> None:
    """A ground station listening on the GCS port hears, from 255/195, a NOTICE with the new
    plan's reward against the original's once the plan is on the vehicle."""
    port = free_udp_port()
    vehicle, agent, station = FakeVehicle(port), FakeAgent(port), FakeGroundStation(port)
    store = MissionStore(tmp_path)
    req = hover_request(default_scenario, next_seq=seq_after(default_scenario, Flavour.PX4, 3))

    def uploaded_text() -> Any:
        return next((m for m in list(station.texts) if m.text.startswith("GCS plan 1:")), None)

    async def scenario_run() -> None:
        daemon = make_daemon(default_scenario, port=port, executor=process_pool, store=store)
        async with serving(daemon):
            await upload_original(daemon, default_scenario, system_id=1, flavour=Flavour.PX4,
                                  store=store)
            agent.request(req)
            assert await wait_until(lambda: uploaded_text() is not None, timeout_s=6.0)
            result = daemon.replanner.last[1]
        text = uploaded_text()
        assert text.text.startswith(f"GCS plan 1: reward {result.reward:.0f} (orig "
                                    f"{result.original_reward:.0f}), ")
        assert text.text.endswith(" s left") and len(text.text) <= 50
        assert text.severity == int(Severity.NOTICE)
        assert (text.get_srcSystem(), text.get_srcComponent()) == (GCS_SYSTEM_ID,
                                                                   GCS_COMPONENT_ID)

    with endpoints(vehicle, agent, station):
        asyncio.run(scenario_run())


def test_malformed_request_is_refused_and_serving_goes_on(
        default_scenario: Scenario, process_pool: ProcessPoolExecutor,  # noqa: F811
        tmp_path: Path) -> None:
    """A NaN energy is refused as BAD_REQUEST; the next good request is planned and uploaded."""
    port = free_udp_port()
    vehicle, agent = FakeVehicle(port), FakeAgent(port)
    store = MissionStore(tmp_path)
    seq = seq_after(default_scenario, Flavour.PX4, 3)

    async def scenario_run() -> None:
        daemon = make_daemon(default_scenario, port=port, executor=process_pool, store=store)
        async with serving(daemon):
            await upload_original(daemon, default_scenario, system_id=1, flavour=Flavour.PX4,
                                  store=store)
            agent.request(hover_request(default_scenario, request_id=1, next_seq=seq,
                                        remaining_energy_wh=math.nan))
            assert await wait_until(lambda: agent.final_for(1) is not None, timeout_s=3.0)
            agent.request(hover_request(default_scenario, request_id=2, next_seq=seq))
            assert await wait_until(lambda: agent.final_for(2) is not None, timeout_s=6.0)
        bad, good = agent.final_for(1), agent.final_for(2)
        assert bad is not None and good is not None
        assert (bad.msg.state, bad.msg.reason) == (ReplanState.REFUSED, ReplanReason.BAD_REQUEST)
        assert good.msg.state == ReplanState.UPLOADED

    with endpoints(vehicle, agent):
        asyncio.run(scenario_run())


def test_unknown_vehicle_is_refused(default_scenario: Scenario,
                                    process_pool: ProcessPoolExecutor,  # noqa: F811
                                    tmp_path: Path) -> None:
    """A request from a sysid with no autopilot heartbeat and no mission is refused NO_MISSION."""
    port = free_udp_port()
    stranger = FakeAgent(port, system_id=7)

    async def scenario_run() -> None:
        daemon = make_daemon(default_scenario, port=port, executor=process_pool,
                             store=MissionStore(tmp_path))
        async with serving(daemon):
            stranger.request(hover_request(default_scenario, system_id=7, next_seq=5))
            assert await wait_until(lambda: stranger.final_for(1) is not None, timeout_s=3.0)
        final = stranger.final_for(1)
        assert final is not None
        assert (final.msg.state, final.msg.reason) == (ReplanState.REFUSED,
                                                       ReplanReason.NO_MISSION)

    with endpoints(stranger):
        asyncio.run(scenario_run())


def test_two_vehicles_within_100_ms_are_both_answered_in_time(
        default_scenario: Scenario, process_pool: ProcessPoolExecutor,  # noqa: F811
        tmp_path: Path) -> None:
    """Requests from vehicles 1 and 2, 50 ms apart: both plans are uploaded, each planned within
    its deadline and answered within the deadline plus upload and readback."""
    port = free_udp_port()
    deadline_s = default_scenario.replanning.deadline_s
    vehicles = [FakeVehicle(port, system_id=n) for n in (1, 2)]
    agents = [FakeAgent(port, system_id=n) for n in (1, 2)]
    store = MissionStore(tmp_path)
    seq = seq_after(default_scenario, Flavour.PX4, 3)
    sent: dict[int, float] = {}

    async def scenario_run() -> None:
        daemon = make_daemon(default_scenario, port=port, executor=process_pool, store=store)
        async with serving(daemon):
            for n in (1, 2):
                await upload_original(daemon, default_scenario, system_id=n,
                                      flavour=Flavour.PX4, store=store)
            sent[1] = agents[0].request(hover_request(default_scenario, system_id=1,
                                                      next_seq=seq))
            await asyncio.sleep(0.05)
            sent[2] = agents[1].request(hover_request(default_scenario, system_id=2,
                                                      next_seq=seq))
            assert await wait_until(lambda: all(a.final_for(1) for a in agents), timeout_s=8.0)
            for n in (1, 2):
                r = daemon.replanner.last[n]
                assert r.build_s + r.search_s + r.convert_s <= deadline_s
        for n, agent in zip((1, 2), agents):
            final = agent.final_for(1)
            assert final is not None and final.msg.state == ReplanState.UPLOADED
            assert final.at_s - sent[n] <= deadline_s + 0.5, final.at_s - sent[n]
            assert len(vehicles[n - 1].stored()) == final.msg.item_count

    with endpoints(*vehicles, *agents):
        asyncio.run(scenario_run())


def test_gcs_upload_puts_the_original_mission_and_sends_leg_budgets(
        default_scenario: Scenario, tmp_path: Path) -> None:
    """`gcs upload --scenario default` uploads the original mission (verified), records it, and
    the agent receives LEG_BUDGETS for every row with that mission's CRC32, and acknowledges."""
    from gcs.cli import main

    port = free_udp_port()
    vehicle, agent = FakeVehicle(port), FakeAgent(port)
    prepared = prepare(original_mission(default_scenario), default_scenario, Flavour.PX4)
    with endpoints(vehicle, agent):
        code = main(["upload", "--scenario", "default", "--connect", f"udpin:127.0.0.1:{port}",
                     "--vehicle", "1", "--state-dir", str(tmp_path), "--wait", "3"])
        stored = vehicle.stored()
    assert code == 0
    assert len(stored) == len(prepared.rows)
    assert same_mission(stored, prepared.rows, Flavour.PX4)
    crc = MissionStore(tmp_path).get(1)
    assert crc is not None and crc.kind == "original"
    legs = sorted({m.leg_index_start: m for m in agent.budgets}.values(),
                  key=lambda m: m.leg_index_start)
    assert {m.mission_crc32 for m in legs} == {crc.crc32}
    times = [t for m in legs for t in m.time_s[:m.count]]
    assert len(times) == legs[0].total_legs == len(stored)
    assert np.allclose(times, prepared.leg_time_s, rtol=1e-6)


def test_gcs_upload_without_a_vehicle_exits_4(tmp_path: Path) -> None:
    """No heartbeat within --wait: a clear error and exit code 4, nothing recorded."""
    from gcs.cli import main

    port = free_udp_port()
    code = main(["upload", "--scenario", "default", "--connect", f"udpin:127.0.0.1:{port}",
                 "--state-dir", str(tmp_path), "--wait", "0.3"])
    assert code == 4
    assert MissionStore(tmp_path).get(1) is None
