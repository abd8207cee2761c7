"""The live simulator on 127.0.0.1 against pymavlink clients (telemetry, mavwp, routing, clock)."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from pymavlink import mavwp

from missions.items import Flavour, ItemRow, same_mission
from missions.mavlink import codec
from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.scenario import Scenario
from mavlink_sim.config import SimConfig
from mavlink_sim.plan import original_rows
from mavlink_sim.vehicle.records import FlightMode
from tests.mavlink_sim.live import SimThread, free_udp_port, gcs_client, say_hello, wait_for

pytestmark = pytest.mark.integration


@pytest.fixture
def ports() -> tuple[int, int]:
    return free_udp_port(), free_udp_port()


def _sim(scenario: Scenario, ports: tuple[int, int], **kw: Any) -> SimThread:
    return SimThread(SimConfig(scenario=scenario, gcs_port=ports[0], companion_port=ports[1],
                               **kw))


@pytest.fixture
def live(default_scenario: Scenario, ports: tuple[int, int]) -> Iterator[tuple[SimThread, Any]]:
    gcs = gcs_client(ports[0])
    with _sim(default_scenario, ports, speedup=10.0, autostart=True) as sim:
        say_hello(gcs)
        yield sim, gcs
    gcs.close()


def test_telemetry_streams_arrive(live: tuple[SimThread, Any]) -> None:
    """Heartbeat with CUSTOM_MODE_ENABLED, position, battery and the vehicle clock arrive."""
    sim, gcs = live
    beat = wait_for(gcs, "HEARTBEAT")
    assert beat.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert beat.autopilot == mavlink.MAV_AUTOPILOT_PX4
    for kind in ("GLOBAL_POSITION_INT", "BATTERY_STATUS", "SYS_STATUS", "ATTITUDE",
                 "VFR_HUD", "EXTENDED_SYS_STATE", "HOME_POSITION", "MISSION_CURRENT"):
        assert wait_for(gcs, kind, timeout_s=3.0) is not None, kind
    clock = wait_for(gcs, "SYSTEM_TIME")
    vehicle_ms = sim.call(lambda: sim.vehicle_endpoint.vehicle.time_s * 1000.0)
    assert abs(clock.time_boot_ms - vehicle_ms) < 2000  # 10x: 0.2 s of wall lag at most


def test_command_long_is_acknowledged_by_the_autopilot(live: tuple[SimThread, Any]) -> None:
    """DO_SET_MODE hold gets COMMAND_ACK from 1/1 and the heartbeat shows AUTO.LOITER."""
    _, gcs = live
    gcs.mav.command_long_send(1, 1, 176, 0, 1, 4, 3, math.nan, math.nan, math.nan, math.nan)
    ack = wait_for(gcs, "COMMAND_ACK", condition=lambda m: m.command == 176)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert (ack.get_srcSystem(), ack.get_srcComponent()) == (1, 1)
    assert wait_for(gcs, "HEARTBEAT", condition=lambda m: m.custom_mode == 0x03040000)


def _wpl_file(scenario: Scenario, path: Path) -> None:
    """The original mission written as QGC WPL 110 by mavwp itself (home in line 0)."""
    loader = mavwp.MAVWPLoader()
    for row in original_rows(scenario, Flavour.ARDUPILOT):
        loader.add(mavlink.MAVLink_mission_item_message(
            1, 1, row.seq, row.frame, row.command, row.current, row.autocontinue, row.param1,
            row.param2, row.param3, row.param4, row.x / 1e7, row.y / 1e7, row.z, 0))
    loader.save(str(path))


def _int_of(item: Any) -> Any:
    frame = item.frame
    return mavlink.MAVLink_mission_item_int_message(
        1, 1, item.seq, frame, item.command, item.current, item.autocontinue, item.param1,
        item.param2, item.param3, item.param4, round(item.x * 1e7), round(item.y * 1e7),
        item.z, 0)


def test_mavwp_upload_and_download_item_by_item(default_scenario: Scenario,
                                                ports: tuple[int, int], tmp_path: Path) -> None:
    """A mavwp-loaded WPL file goes up item by item (ArduPilot flavour, home at seq 0) and
    comes back as ArduPilot keeps it (row 0 its own home); the vehicle flies the uploaded rows."""
    _wpl_file(default_scenario, tmp_path / "m.txt")
    loader = mavwp.MAVWPLoader()
    n = loader.load(str(tmp_path / "m.txt"))
    sent = [_int_of(loader.wp(k)) for k in range(n)]
    gcs = gcs_client(ports[0])
    with _sim(default_scenario, ports, flavour=Flavour.ARDUPILOT) as sim:
        say_hello(gcs)
        gcs.mav.mission_count_send(1, 1, n, 0)
        for _ in range(n):
            req = wait_for(gcs, "MISSION_REQUEST_INT")
            assert req is not None
            gcs.mav.send(sent[req.seq])
        ack = wait_for(gcs, "MISSION_ACK")
        assert ack is not None and ack.type == mavlink.MAV_MISSION_ACCEPTED
        gcs.mav.mission_request_list_send(1, 1, 0)
        count = wait_for(gcs, "MISSION_COUNT")
        assert count.count == n
        got = []
        for seq in range(n):
            gcs.mav.mission_request_int_send(1, 1, seq, 0)
            got.append(wait_for(gcs, "MISSION_ITEM_INT", condition=lambda m, s=seq: m.seq == s))
        gcs.mav.mission_ack_send(1, 1, 0, 0)
        assert same_mission([codec.item_int_to_row(m) for m in got],
                            [codec.item_int_to_row(m) for m in sent], Flavour.ARDUPILOT)
        rows: tuple[ItemRow, ...] = sim.call(lambda: sim.vehicle_endpoint.vehicle.rows)
        assert len(rows) == n
    gcs.close()


def test_replan_request_is_routed_from_companion_to_gcs(default_scenario: Scenario,
                                                        ports: tuple[int, int]) -> None:
    """Our dialect's REPLAN_REQUEST from the onboard agent (1/191) reaches the GCS (255/195)
    through the vehicle's router, unchanged."""
    gcs = gcs_client(ports[0])
    agent = gcs_client(ports[1], system=1, component=AGENT_COMPONENT_ID)
    with _sim(default_scenario, ports):
        say_hello(gcs)
        say_hello(agent)
        time.sleep(0.2)
        agent.mav.replan_request_send(GCS_SYSTEM_ID, GCS_COMPONENT_ID, 42, 1234, 0, 0, 30.0, 3,
                                      1.0, 0.1, 2.0, 0.2,
                                      3.0, 0.3, 1, 1.0, 0.5, 0.25, 1.0, 0.0)
        msg = wait_for(gcs, "REPLAN_REQUEST")
        assert msg is not None and msg.request_id == 42
        assert (msg.get_srcSystem(), msg.get_srcComponent()) == (1, AGENT_COMPONENT_ID)
    for c in (gcs, agent):
        c.close()


def test_speedup_drops_to_real_time_while_holding(default_scenario: Scenario,
                                                  ports: tuple[int, int]) -> None:
    """At 20x the clock runs 20x in flight and 1x in HOLD."""
    gcs = gcs_client(ports[0])
    with _sim(default_scenario, ports, speedup=20.0, autostart=True) as sim:
        say_hello(gcs)
        time.sleep(1.0)  # past the 15 s climb
        v = sim.vehicle_endpoint.vehicle
        t0, w0 = sim.call(lambda: v.time_s), time.monotonic()
        time.sleep(1.0)
        flying = (sim.call(lambda: v.time_s) - t0) / (time.monotonic() - w0)
        assert sim.call(lambda: v.set_mode(FlightMode.HOLD)).value == "accepted"
        time.sleep(0.3)
        t1, w1 = sim.call(lambda: v.time_s), time.monotonic()
        time.sleep(1.0)
        holding = (sim.call(lambda: v.time_s) - t1) / (time.monotonic() - w1)
    gcs.close()
    assert flying == pytest.approx(20.0, rel=0.15)
    assert holding == pytest.approx(1.0, rel=0.15)


def test_start_at_resumes_just_before_the_fault(default_scenario: Scenario,
                                                ports: tuple[int, int]) -> None:
    """--start-at 200 goes live at 200 s of flight; the fault (207 s) shows up in STATUSTEXT."""
    gcs = gcs_client(ports[0])
    with _sim(default_scenario, ports, speedup=10.0, start_at_s=200.0) as sim:
        say_hello(gcs)
        text = wait_for(gcs, "STATUSTEXT", timeout_s=4.0, condition=lambda m: "Fault" in m.text)
        assert text is not None and text.severity == mavlink.MAV_SEVERITY_WARNING
        onset = sim.call(lambda: sim.vehicle_endpoint.vehicle.fault_onset_s)
        assert onset == pytest.approx(207.0, abs=1.0)
    gcs.close()


def test_one_process_serves_several_vehicles(default_scenario: Scenario,
                                             ports: tuple[int, int]) -> None:
    """--vehicles 2: sysids 1 and 2 both heartbeat to the GCS port."""
    gcs = gcs_client(ports[0])
    with _sim(default_scenario, (ports[0], 20000 + ports[1] % 20000), vehicles=2):
        seen: set[int] = set()
        for _ in range(20):
            beat = wait_for(gcs, "HEARTBEAT", timeout_s=1.0)
            if beat is not None:
                seen.add(beat.get_srcSystem())
            if seen == {1, 2}:
                break
    gcs.close()
    assert seen == {1, 2}


def test_udpin_link_answers_whoever_writes(default_scenario: Scenario) -> None:
    """With --link udpin:127.0.0.1:P the vehicle binds P and replies to a udpout client."""
    from pymavlink import mavutil
    port = free_udp_port()
    config = SimConfig(scenario=default_scenario, links=(f"udpin:127.0.0.1:{port}",))
    with SimThread(config):
        client = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=GCS_SYSTEM_ID,
                                            source_component=GCS_COMPONENT_ID)
        client.mav.heartbeat_send(6, 8, 0, 0, 0)
        assert wait_for(client, "HEARTBEAT", timeout_s=3.0) is not None
        client.close()
