"""The vehicle's MAVLink face without sockets: commands, routing, mission protocol, telemetry."""

from __future__ import annotations

import math

import pytest

from missions.items import Flavour, ItemRow
from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.mission_client import UploadClient
from missions.scenario import Scenario
from mavlink_sim.plan import original_rows
from mavlink_sim.vehicle.records import FlightMode
from tests.mavlink_sim.wire import Client, FakeLink, make_endpoint

NAN = math.nan


def _fly_to_hold(client: Client) -> None:
    ep = client.ep
    assert client.command(400, 1).result == mavlink.MAV_RESULT_ACCEPTED
    assert client.command(22, 0, 0, 0, NAN, NAN, NAN, 30.0).result == mavlink.MAV_RESULT_ACCEPTED
    for _ in range(300):
        ep.vehicle.step(0.1)
    assert ep.vehicle.mode is FlightMode.HOLD and ep.vehicle.airborne


def _upload(client: Client, rows: list[ItemRow] | tuple[ItemRow, ...]) -> UploadClient:
    up = UploadClient(list(rows), target_system=1, target_component=1, source_system=GCS_SYSTEM_ID,
                      source_component=GCS_COMPONENT_ID)
    pending = up.start(0.0)
    for _ in range(5 * len(rows) + 10):
        client.link.clear()
        for m in pending:
            client.send(m)
        replies = client.link.messages()
        pending = [out for r in replies for out in up.on_message(r, 0.0)]
        if up.done:
            break
    return up


def test_arm_and_takeoff_are_acknowledged(default_scenario: Scenario) -> None:
    """ARM then NAV_TAKEOFF (PX4: param7 AMSL) climb the vehicle to 30 m and hold."""
    ep, gcs, _ = make_endpoint(default_scenario)
    _fly_to_hold(Client(ep, gcs))
    assert ep.vehicle.position_enu_m[2] == pytest.approx(30.0, abs=0.3)


def test_unknown_command_is_unsupported(default_scenario: Scenario) -> None:
    """A command the vehicle does not know gets MAV_RESULT_UNSUPPORTED."""
    ep, gcs, _ = make_endpoint(default_scenario)
    assert Client(ep, gcs).command(2500).result == mavlink.MAV_RESULT_UNSUPPORTED


@pytest.mark.parametrize("command", [400, 176, 300, 192, 511, 512, 224, 22])
def test_nan_params_never_crash(default_scenario: Scenario, command: int) -> None:
    """All-NaN params get an ACK (denied or accepted), never an exception."""
    ep, gcs, _ = make_endpoint(default_scenario)
    ack = Client(ep, gcs).command(command)
    assert ack.result in (mavlink.MAV_RESULT_DENIED, mavlink.MAV_RESULT_ACCEPTED,
                          mavlink.MAV_RESULT_UNSUPPORTED)
    assert ep.errors == 0


def test_px4_do_set_mode_hold(default_scenario: Scenario) -> None:
    """DO_SET_MODE 1/4/3 (what MAVSDK's hold sends to PX4) holds; the heartbeat says so."""
    ep, gcs, _ = make_endpoint(default_scenario)
    client = Client(ep, gcs)
    _fly_to_hold(client)
    ep.vehicle.reposition(60.0, 170.0, 30.0)
    assert client.command(176, 1, 4, 3).result == mavlink.MAV_RESULT_ACCEPTED
    assert ep.vehicle.holding
    gcs.clear()
    ep.heartbeat()
    assert gcs.of_type("HEARTBEAT")[0].custom_mode == 0x03040000


def test_ardupilot_mode_numbers(default_scenario: Scenario) -> None:
    """With --flavour ardupilot, DO_SET_MODE param2 = 6 is RTL and the heartbeat says 6."""
    ep, gcs, _ = make_endpoint(default_scenario, flavour=Flavour.ARDUPILOT)
    client = Client(ep, gcs)
    _fly_to_hold(client)
    assert client.command(176, 1, 6, 0).result == mavlink.MAV_RESULT_ACCEPTED
    gcs.clear()
    ep.heartbeat()
    beat = gcs.of_type("HEARTBEAT")[0]
    assert (beat.autopilot, beat.custom_mode) == (mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 6)


def test_autopilot_version_has_mission_int(default_scenario: Scenario) -> None:
    """REQUEST_MESSAGE(148) is ACKed and answered with MISSION_INT among the capabilities."""
    ep, gcs, _ = make_endpoint(default_scenario)
    client = Client(ep, gcs)
    client.command(512, 148)
    version = gcs.of_type("AUTOPILOT_VERSION")[0]
    assert version.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT


def test_home_position_on_request(default_scenario: Scenario) -> None:
    """MAV_CMD_GET_HOME_POSITION (MAVProxy) gets an ACK and a HOME_POSITION at the base."""
    ep, gcs, _ = make_endpoint(default_scenario)
    Client(ep, gcs).command(410)
    home = gcs.of_type("HOME_POSITION")[0]
    lat, lon, _ = default_scenario.environment.to_geodetic(default_scenario.environment.base.enu_m)
    assert (home.latitude, home.longitude) == (round(lat * 1e7), round(lon * 1e7))


def test_set_message_interval_changes_a_stream(default_scenario: Scenario) -> None:
    """BATTERY_STATUS at 10 Hz gives 10 messages per vehicle second; -1 stops it."""
    ep, gcs, _ = make_endpoint(default_scenario)
    client = Client(ep, gcs)
    assert client.command(511, 147, 1e5).result == mavlink.MAV_RESULT_ACCEPTED
    gcs.clear()
    for _ in range(10):
        ep.vehicle.step(0.1)
        ep.publish(ep.vehicle.snapshot(), [])
    assert len(gcs.of_type("BATTERY_STATUS")) == 10
    client.command(511, 147, -1)
    gcs.clear()
    for _ in range(20):
        ep.vehicle.step(0.1)
        ep.publish(ep.vehicle.snapshot(), [])
    assert gcs.of_type("BATTERY_STATUS") == []


def test_battery_status_reports_what_an_autopilot_knows(default_scenario: Scenario) -> None:
    """Cell voltages per series group, measured current, coulomb-count %, time_remaining 0."""
    ep, gcs, _ = make_endpoint(default_scenario)
    _fly_to_hold(Client(ep, gcs))
    gcs.clear()
    ep.send(ep.telemetry.message(147, ep.vehicle.snapshot()))  # type: ignore[arg-type]
    b = gcs.of_type("BATTERY_STATUS")[0]
    pack = ep.vehicle.pack
    assert b.voltages[:4] == [round(v * 1000) for v in pack.cell_voltages_v]
    assert b.voltages[4] == 65535 and b.time_remaining == 0
    assert b.current_battery == round(pack.measured_current_a * 100)
    used = pack.measured_charge_drawn_ah / ep.vehicle.world.nominal_capacity_ah
    assert b.battery_remaining == round(100 * (1 - used))


def test_messages_route_between_links_by_target(default_scenario: Scenario) -> None:
    """A REPLAN_REQUEST from the companion (1/191) to the GCS (255/195) reaches the GCS link
    unchanged; a message for the autopilot itself is not forwarded."""
    ep, gcs_link, comp_link = make_endpoint(default_scenario)
    gcs = Client(ep, gcs_link)
    agent = Client(ep, comp_link, system=1, component=AGENT_COMPONENT_ID)
    gcs.send(gcs.mav.heartbeat_encode(6, 8, 0, 0, 0))
    assert [m.get_type() for m in comp_link.messages()] == ["HEARTBEAT"]
    gcs_link.clear()
    frame = agent.frame(agent.mav.replan_request_encode(
        GCS_SYSTEM_ID, GCS_COMPONENT_ID, 7, 1000, 0, 0, 30.0, 3, 1.0, 0.1, 2.0, 0.2, 3.0, 0.3, 1,
        1.0, 0.0, 0.0, 1.0, 0.0))
    ep.on_datagram(comp_link, frame, 0.0)  # type: ignore[arg-type]
    assert gcs_link.sent == [frame]
    gcs_link.clear()
    agent.send(agent.mav.command_long_encode(1, 1, 2500, 0, 0, 0, 0, 0, 0, 0, 0))
    assert [m.get_type() for m in gcs_link.messages()] == []


def test_broadcast_is_not_sent_back_where_it_came_from(default_scenario: Scenario) -> None:
    """A heartbeat from the GCS goes to the companion link only."""
    ep, gcs_link, comp_link = make_endpoint(default_scenario)
    gcs = Client(ep, gcs_link)
    gcs.send(gcs.mav.heartbeat_encode(6, 8, 0, 0, 0))
    assert gcs_link.sent == [] and len(comp_link.sent) == 1


def test_upload_in_hold_replaces_mission_and_keeps_holding(default_scenario: Scenario) -> None:
    """A complete upload becomes the active mission; in HOLD the vehicle stays, seq 0."""
    ep, gcs_link, _ = make_endpoint(default_scenario)
    client = Client(ep, gcs_link)
    _fly_to_hold(client)
    rows = original_rows(default_scenario)
    up = _upload(client, rows)
    assert up.done and up.result is not None and up.result.count == len(rows)  # type: ignore[union-attr]
    assert ep.vehicle.rows == ep.missions.stored(0)
    assert ep.vehicle.mode is FlightMode.HOLD and ep.vehicle.current_seq == 0


def test_abandoned_upload_leaves_the_active_mission(default_scenario: Scenario) -> None:
    """COUNT, then silence past PX4's 5 s protocol timeout: the vehicle re-requested, gave up,
    and its mission is unchanged."""
    ep, gcs_link, _ = make_endpoint(default_scenario)
    ep.load_mission(original_rows(default_scenario))
    before = ep.vehicle.rows
    client = Client(ep, gcs_link)
    client.send(client.mav.mission_count_encode(1, 1, 5, 0))
    for t in range(1, 60):
        ep.tick(0.1 * t)  # the server re-requests every 0.25 s, then gives up at 5 s
    assert ep.vehicle.rows == before and not ep.missions.busy


def test_mission_set_current_answers_with_mission_current(default_scenario: Scenario) -> None:
    """MISSION_SET_CURRENT moves the current item and MISSION_CURRENT confirms it."""
    ep, gcs_link, _ = make_endpoint(default_scenario)
    ep.load_mission(original_rows(default_scenario))
    client = Client(ep, gcs_link)
    client.send(client.mav.mission_set_current_encode(1, 1, 4))
    assert ep.vehicle.current_seq == 4
    assert gcs_link.of_type("MISSION_CURRENT")[-1].seq == 4


def test_reposition_with_command_int(default_scenario: Scenario) -> None:
    """COMMAND_INT DO_REPOSITION in GLOBAL_RELATIVE_ALT_INT flies to that point."""
    ep, gcs_link, _ = make_endpoint(default_scenario)
    client = Client(ep, gcs_link)
    _fly_to_hold(client)
    env = default_scenario.environment
    lat, lon, _ = env.to_geodetic(env.base.enu_m + [20.0, -10.0, 0.0])
    client.link.clear()
    client.send(client.mav.command_int_encode(1, 1, 6, 192, 0, 0, -1, 0, 0, NAN,
                                              round(lat * 1e7), round(lon * 1e7), 25.0))
    assert client.link.of_type("COMMAND_ACK")[0].result == mavlink.MAV_RESULT_ACCEPTED
    for _ in range(300):
        ep.vehicle.step(0.1)
    e, n, u = ep.vehicle.position_enu_m
    assert (e, n, u) == pytest.approx((env.base.east_m + 20, env.base.north_m - 10, 25.0),
                                      abs=0.3)


def test_mission_item_reached_and_statustext_on_events(default_scenario: Scenario) -> None:
    """Reaching an item sends MISSION_ITEM_REACHED and a STATUSTEXT."""
    ep, gcs_link, _ = make_endpoint(default_scenario)
    ep.load_mission(original_rows(default_scenario))
    ep.vehicle.arm()
    ep.vehicle.start_mission()
    for _ in range(300):
        ep.vehicle.step(0.1)
        ep.publish(ep.vehicle.snapshot(), ep.vehicle.drain_events())
    assert [m.seq for m in gcs_link.of_type("MISSION_ITEM_REACHED")][:1] == [0]
    assert any(b"Takeoff" in bytes(m.text, "ascii") if isinstance(m.text, str) else False
               for m in gcs_link.of_type("STATUSTEXT"))


def test_unsupported_messages_are_ignored(default_scenario: Scenario) -> None:
    """A PARAM_REQUEST_LIST (unsupported here) is dropped without error."""
    ep, gcs_link, _ = make_endpoint(default_scenario)
    client = Client(ep, gcs_link)
    client.send(client.mav.param_request_list_encode(1, 1))
    assert ep.errors == 0 and gcs_link.sent == []


def test_fake_link_helper_parses_what_it_got() -> None:
    """The test helper decodes frames it was given (guards the other tests)."""
    link = FakeLink("x")
    assert link.messages() == []
