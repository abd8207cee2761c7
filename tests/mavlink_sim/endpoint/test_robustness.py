"""Hostile input: mutated valid-CRC frames, garbage, out-of-range fields, broken uploads."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from missions.items import ItemRow
from missions.mavlink import uav_replan_dialect as mavlink
from missions.scenario import Scenario
from mavlink_sim.config import SimConfig
from mavlink_sim.endpoint.fuzz import Fuzzer
from mavlink_sim.plan import original_rows
from tests.mavlink_sim.live import SimThread, free_udp_port, gcs_client, say_hello, wait_for
from tests.mavlink_sim.wire import Client, make_endpoint


def test_ten_thousand_mutated_frames_change_nothing_they_should_not(
        default_scenario: Scenario) -> None:
    """10^4 valid-CRC frames with random payloads plus garbage: no handler fails, the
    active mission is the one loaded, and the vehicle still answers."""
    ep, gcs, _ = make_endpoint(default_scenario)
    ep.load_mission(original_rows(default_scenario))
    before = ep.missions.stored(0)
    fuzz = Fuzzer(np.random.default_rng(0))
    for k, data in enumerate(fuzz.stream(12_000)):
        ep.on_datagram(gcs, data, 0.001 * k)  # type: ignore[arg-type]
        if k % 50 == 0:
            ep.tick(0.001 * k)
            ep.vehicle.step(0.1)
    assert ep.errors == 0
    assert sum(ep.received.values()) > 9000
    assert ep.vehicle.rows == before and ep.missions.stored(0) == before
    assert Client(ep, gcs).command(512, 148).result == mavlink.MAV_RESULT_ACCEPTED


@pytest.mark.parametrize("params", [
    (math.inf, -math.inf, math.nan, 1e30, -1e30, 0.0, 0.0),
    (1e38, 1e38, 1e38, 1e38, 1e38, 1e38, 1e38),
])
@pytest.mark.parametrize("command", [400, 22, 176, 300, 192, 511, 512, 224])
def test_out_of_range_command_params_are_refused_or_clamped(
        default_scenario: Scenario, command: int, params: tuple[float, ...]) -> None:
    """Infinities and huge values get an ACK; the vehicle state stays finite."""
    ep, gcs, _ = make_endpoint(default_scenario)
    ack = Client(ep, gcs).command(command, *params)
    assert ack.result in (mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_DENIED,
                          mavlink.MAV_RESULT_UNSUPPORTED)
    ep.vehicle.step(1.0)
    assert all(math.isfinite(x) for x in ep.vehicle.position_enu_m) and ep.errors == 0


def test_oversized_mission_count_is_refused(default_scenario: Scenario) -> None:
    """MISSION_COUNT 65535 is NO_SPACE; the mission stays."""
    ep, gcs, _ = make_endpoint(default_scenario)
    ep.load_mission(original_rows(default_scenario))
    client = Client(ep, gcs)
    client.send(client.mav.mission_count_encode(1, 1, 65535, 0))
    assert gcs.of_type("MISSION_ACK")[0].type == mavlink.MAV_MISSION_NO_SPACE
    assert len(ep.vehicle.rows) == len(original_rows(default_scenario))


def test_restarted_upload_replaces_only_when_complete(default_scenario: Scenario) -> None:
    """Half an upload, then a new COUNT restarts it: the old mission flies until the new one
    has fully arrived, then the new one is active."""
    ep, gcs, _ = make_endpoint(default_scenario)
    ep.load_mission(original_rows(default_scenario))
    old = ep.vehicle.rows
    new: tuple[ItemRow, ...] = old[:6] + old[-1:]
    client = Client(ep, gcs)

    def item(k: int, row: ItemRow) -> object:
        return client.mav.mission_item_int_encode(
            1, 1, k, row.frame, row.command, row.current, row.autocontinue, row.param1,
            row.param2, row.param3, row.param4, row.x, row.y, row.z, 0)

    client.send(client.mav.mission_count_encode(1, 1, len(new), 0))
    for k, row in enumerate(new[:3]):
        client.send(item(k, row))
    assert ep.vehicle.rows == old
    client.send(client.mav.mission_count_encode(1, 1, len(new), 0))
    for k, row in enumerate(new):
        assert ep.vehicle.rows == old
        client.send(item(k, row))
    assert len(ep.vehicle.rows) == len(new)
    assert gcs.of_type("MISSION_ACK")[-1].type == mavlink.MAV_MISSION_ACCEPTED


@pytest.mark.integration
def test_live_vehicle_survives_a_udp_flood_of_hostile_frames(default_scenario: Scenario) -> None:
    """3000 mutated frames and garbage datagrams over UDP: the vehicle keeps its heartbeat,
    answers a command, and its mission is the one it had."""
    port = free_udp_port()
    gcs = gcs_client(port)
    config = SimConfig(scenario=default_scenario, speedup=5.0, autostart=True, gcs_port=port,
                       companion_port=free_udp_port())
    with SimThread(config) as sim:
        say_hello(gcs)
        before = sim.call(lambda: sim.vehicle_endpoint.vehicle.rows)
        fuzz = Fuzzer(np.random.default_rng(1))
        for k, data in enumerate(fuzz.stream(3000)):
            gcs.write(data)
            if k % 200 == 0:
                time.sleep(0.01)  # a flood, but one the socket buffer can hold
        time.sleep(0.3)
        while gcs.recv_match(blocking=False) is not None:
            pass  # the flood's own replies
        gcs.mav.command_long_send(1, 1, 512, 0, 148, 0, 0, 0, 0, 0, 0)
        assert wait_for(gcs, "AUTOPILOT_VERSION", timeout_s=3.0) is not None
        assert wait_for(gcs, "HEARTBEAT", timeout_s=3.0) is not None
        assert sim.call(lambda: sim.vehicle_endpoint.vehicle.rows) == before
        assert sim.call(lambda: sim.vehicle_endpoint.errors) == 0
    gcs.close()
