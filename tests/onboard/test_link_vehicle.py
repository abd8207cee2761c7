"""The pymavlink link against a small fake autopilot over UDP on 127.0.0.1."""

from __future__ import annotations

import asyncio
import dataclasses
import logging
import random
import socket
from collections.abc import Awaitable, Callable
from typing import Any

import pytest

from missions.items import Flavour, mission_to_rows
from missions.loader import load_scenario
from missions.mavlink import uav_replan_dialect as d
from missions.mavlink.identity import (
    AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID, QGC_COMPONENT_ID,
)
from missions.mavlink.replan import ReplanFault, ReplanRequest, ReplanState, ReplanStatus
from missions.mavlink.signing import SigningKey, secure_link
from missions.mavlink.statustext import OperatorText, Severity
from missions.mavlink.transfer import REFUSAL_BACKOFF_S, MissionResult
from onboard.config import LinkConfig
from onboard.link.budgets import MissionBudgets
from onboard.link.commands import CommandTimeouts
from onboard.link.connection import LinkError
from onboard.link.modes import Mode
from onboard.link.streams import WANTED_HZ
from onboard.link.vehicle import MavlinkVehicleLink
from tests.onboard.integration.wire import FakeVehicle, free_udp_port

pytestmark = pytest.mark.timeout(30)


def _rows() -> tuple[Any, ...]:
    from missions.plan_items import original_mission

    return tuple(mission_to_rows(original_mission(load_scenario("default")).mission,
                                 Flavour.PX4))


def _with_link(body: Callable[[MavlinkVehicleLink, FakeVehicle], Awaitable[None]], *,
               rows: tuple[Any, ...] = (), gcs_ids: tuple[int, int] | None = None,
               key: SigningKey | None = None) -> None:
    """``body`` against a fake vehicle; with ``key`` both sign (and the agent requires it)."""
    async def main() -> None:
        port = free_udp_port()
        config = LinkConfig(connect=f"udpin:127.0.0.1:{port}")
        if gcs_ids is not None:
            config = dataclasses.replace(config, gcs_system_id=gcs_ids[0],
                                         gcs_component_id=gcs_ids[1])
        link = MavlinkVehicleLink(config, series_cells=4, signing_key=key,
                                  command_timeouts=CommandTimeouts(ack_timeout_s=0.2, attempts=3))
        vehicle = FakeVehicle(port, rows=rows)
        if key is not None:
            secure_link(vehicle.conn, key, policy="require_signed", link_id=30)
        try:
            async with asyncio.TaskGroup() as tg:
                tasks = [tg.create_task(link.run()), tg.create_task(vehicle.run())]
                await link.wait_ready(5.0)
                try:
                    await body(link, vehicle)
                finally:
                    for t in tasks:
                        t.cancel()
        finally:
            vehicle.close()
    asyncio.run(main())


def _request(request_id: int) -> ReplanRequest:
    return ReplanRequest(
        request_id=request_id, time_boot_ms=100_000, lat_deg=47.3978319, lon_deg=8.545594,
        alt_amsl_m=518.0, next_seq=4, remaining_distance_m=5000.0, remaining_distance_std_m=300.0,
        remaining_flight_time_s=800.0, remaining_flight_time_std_s=50.0,
        remaining_energy_wh=40.0, remaining_energy_std_wh=3.0,
        fault_type=ReplanFault.CELL_LOSS, fault_magnitude=1.0, wind_north_m_s=1.0,
        wind_east_m_s=-2.0, speed_factor=1.0, parasitic_power_w=0.0)


def test_samples_flow_and_the_agent_heartbeats_as_an_onboard_computer() -> None:
    """After wait_ready samples arrive; the vehicle hears a type-18 heartbeat from 1/191."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        sample = await anext(aiter(link.samples()))
        assert sample.cell_voltages_v == (3.9,) * 4 and sample.mode == "MISSION"
        await asyncio.sleep(1.2)
        beats = vehicle.of_type("HEARTBEAT")
        assert beats and all(b.type == 18 and b.autopilot == 8 for b in beats)
        assert {(b.get_srcSystem(), b.get_srcComponent()) for b in beats} == {(1,
                                                                               AGENT_COMPONENT_ID)}
    _with_link(body)


def test_set_mode_waits_for_the_ack() -> None:
    """HOLD goes out as DO_SET_MODE(1, 4, 3) to 1/1 and returns once ACCEPTED."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        await link.set_mode(Mode.HOLD)
        [cmd] = _mode_commands(vehicle)
        assert (cmd.command, cmd.target_system, cmd.target_component) == (176, 1, 1)
        assert (cmd.param1, cmd.param2, cmd.param3) == (1.0, 4.0, 3.0)
        await asyncio.sleep(0.2)
        assert link.state().mode is Mode.HOLD
    _with_link(body)


def test_an_unanswered_command_is_retried_then_fails() -> None:
    """Without an ACK, and with the heartbeat still showing the old mode, the command is
    repeated with confirmation 0, 1, 2, then LinkError."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        vehicle.ack_result = None
        with pytest.raises(LinkError, match="no COMMAND_ACK.*heartbeat still shows MISSION"):
            await link.set_mode(Mode.RTL)
        assert [c.confirmation for c in _mode_commands(vehicle)] == [0, 1, 2]
    _with_link(body)


def test_a_mode_command_whose_acks_are_lost_counts_once_the_heartbeat_shows_the_mode() -> None:
    """The autopilot switches but every COMMAND_ACK is lost: set_mode returns once the
    heartbeat shows HOLD, after the three attempts."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        vehicle.acks_lost = True
        await link.set_mode(Mode.HOLD)
        assert link.state().mode is Mode.HOLD
        assert [c.confirmation for c in _mode_commands(vehicle)] == [0, 1, 2]
    _with_link(body)


def test_a_denied_command_fails_at_once() -> None:
    """DENIED is an answer: no retry."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        vehicle.ack_result = 2
        with pytest.raises(LinkError, match="denied"):
            await link.set_mode(Mode.LAND)
        assert len(_mode_commands(vehicle)) == 1
    _with_link(body)


def _mode_commands(vehicle: FakeVehicle) -> list[Any]:
    return [c for c in vehicle.of_type("COMMAND_LONG") if c.command == 176]


def test_the_link_asks_for_the_telemetry_it_needs() -> None:
    """SET_MESSAGE_INTERVAL to the autopilot (1/1) for messages the vehicle does not send."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        await asyncio.sleep(1.5)
        asks = [c for c in vehicle.of_type("COMMAND_LONG") if c.command == 511]
        assert asks and all((c.target_system, c.target_component) == (1, 1) for c in asks)
        assert {int(c.param1) for c in asks} <= {i for i, _ in WANTED_HZ.values()}
    _with_link(body)


def test_download_returns_the_rows_on_the_vehicle() -> None:
    """The mission protocol download gives back the stored rows, row for row."""
    rows = _rows()

    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        got = await link.download_mission()
        assert len(got) == len(rows) and all(a.same_content(b) for a, b in zip(got, rows))
    _with_link(body, rows=rows)


def test_a_download_refused_while_the_autopilot_is_busy_is_asked_again() -> None:
    """The first REQUEST_LIST draws MAV_MISSION_DENIED (ArduPilot's answer while a GCS uploads):
    the link pauses, asks again and gets the rows."""
    rows = _rows()

    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        real = vehicle.server.on_message
        asked: list[float] = []

        def busy_once(msg: Any, now_s: float) -> list[Any]:
            if msg.get_type() == "MISSION_REQUEST_LIST":
                asked.append(now_s)
                if len(asked) == 1:
                    return vehicle.server._ack(  # noqa: SLF001
                        (msg.get_srcSystem(), msg.get_srcComponent()), MissionResult.DENIED, 0)
            return real(msg, now_s)
        vehicle.server.on_message = busy_once  # type: ignore[method-assign]
        got = await link.download_mission()
        assert len(got) == len(rows) and all(a.same_content(b) for a, b in zip(got, rows))
        assert len(asked) == 2 and asked[1] - asked[0] >= REFUSAL_BACKOFF_S[0]
    _with_link(body, rows=rows)


def test_set_current_waits_for_mission_current() -> None:
    """MISSION_SET_CURRENT returns once MISSION_CURRENT shows the new seq."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        await link.set_current(7)
        assert [m.seq for m in vehicle.of_type("MISSION_SET_CURRENT")] == [7]
        assert link.state().mission_seq == 7
    _with_link(body, rows=_rows())


def test_request_is_resent_until_a_status_for_it_arrives() -> None:
    """REPLAN_REQUEST goes to 255/195, again after the initial 1 s timeout and 2 s after that
    (backed off, nothing measured yet); a REPLAN_STATUS for its id stops that."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        link.request_replan(_request(5))
        await asyncio.sleep(3.3)
        sent = vehicle.of_type("REPLAN_REQUEST")
        assert len(sent) >= 3 and {m.request_id for m in sent} == {5}
        assert (sent[0].target_system, sent[0].target_component) == (GCS_SYSTEM_ID,
                                                                     GCS_COMPONENT_ID)
        assert (sent[0].lat_deg_e7, sent[0].lon_deg_e7) == (473978319, 85455940)
        gcs = d.MAVLink(vehicle.conn, srcSystem=GCS_SYSTEM_ID, srcComponent=GCS_COMPONENT_ID)
        gcs.send(gcs.replan_status_encode(1, AGENT_COMPONENT_ID, 5, int(ReplanState.RECEIVED), 0,
                                          0, 0.0, 0))
        event = await asyncio.wait_for(anext(aiter(link.events())), 2.0)
        assert isinstance(event, ReplanStatus) and event.request_id == 5
        count = len(vehicle.of_type("REPLAN_REQUEST"))
        await asyncio.sleep(1.5)
        assert len(vehicle.of_type("REPLAN_REQUEST")) == count
    _with_link(body)


def _answer(vehicle: FakeVehicle, request_id: int,
            state: ReplanState = ReplanState.RECEIVED) -> None:
    gcs = d.MAVLink(vehicle.conn, srcSystem=GCS_SYSTEM_ID, srcComponent=GCS_COMPONENT_ID)
    gcs.send(gcs.replan_status_encode(1, AGENT_COMPONENT_ID, request_id, int(state), 0, 0,
                                      0.0, 0))


def test_a_garbage_burst_at_the_agent_does_not_hold_back_the_next_status() -> None:
    """100 random 60 KB datagrams at the agent's port, then a REPLAN_STATUS: it arrives within
    a second (each datagram is parsed on its own)."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        link.request_replan(_request(5))
        junk = random.Random(3).randbytes(60_000)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as flood:
            for _ in range(100):
                flood.sendto(junk, vehicle.conn.destination_addr)
        _answer(vehicle, 5)
        event = await asyncio.wait_for(anext(aiter(link.events())), 1.0)
        assert isinstance(event, ReplanStatus) and event.request_id == 5
    _with_link(body)


def test_statuses_that_stop_before_a_final_one_draw_the_request_again() -> None:
    """PLANNING, then silence: the request goes out once more after 2 s (the GCS answers a
    repeat with its latest status); after UPLOADED, silence draws nothing."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        link.request_replan(_request(5))
        await asyncio.sleep(0.1)
        _answer(vehicle, 5, ReplanState.PLANNING)
        await asyncio.wait_for(anext(aiter(link.events())), 2.0)
        await asyncio.sleep(1.5)
        assert len(vehicle.of_type("REPLAN_REQUEST")) == 1
        await asyncio.sleep(1.0)
        assert [m.request_id for m in vehicle.of_type("REPLAN_REQUEST")] == [5, 5]
        _answer(vehicle, 5, ReplanState.UPLOADED)
        await asyncio.wait_for(anext(aiter(link.events())), 2.0)
        await asyncio.sleep(2.5)
        assert len(vehicle.of_type("REPLAN_REQUEST")) == 2
    _with_link(body)


def test_the_status_of_a_request_sent_once_measures_the_round_trip() -> None:
    """Answered before any resend: the round trip to the GCS is measured (about 0.3 s here)."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        assert link.state().gcs_round_trip_s != link.state().gcs_round_trip_s  # nan: none yet
        link.request_replan(_request(5))
        await asyncio.sleep(0.3)
        _answer(vehicle, 5)
        await asyncio.wait_for(anext(aiter(link.events())), 2.0)
        assert 0.3 <= link.state().gcs_round_trip_s < 0.6
    _with_link(body)


def test_a_resent_request_answered_counts_the_initial_timeout_until_one_is_measured() -> None:
    """Answered 1.3 s after the first copy, 0.3 s after the resend: no measurement (Karn), so
    the round trip counts as the initial 1 s timeout; the next request answered without a
    resend replaces it with a measurement."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        link.request_replan(_request(5))
        await asyncio.sleep(1.3)
        assert len(vehicle.of_type("REPLAN_REQUEST")) == 2
        _answer(vehicle, 5)
        await asyncio.wait_for(anext(aiter(link.events())), 2.0)
        assert link.state().gcs_round_trip_s == 1.0
        link.request_replan(_request(6))
        await asyncio.sleep(0.1)
        _answer(vehicle, 6)
        await asyncio.wait_for(anext(aiter(link.events())), 2.0)
        assert 0.1 <= link.state().gcs_round_trip_s < 0.4
    _with_link(body)


def test_leg_budgets_are_acknowledged_to_their_sender() -> None:
    """Each chunk gets LEG_BUDGETS_ACK to 255/195; the complete budgets become an event."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        gcs = d.MAVLink(vehicle.conn, srcSystem=GCS_SYSTEM_ID, srcComponent=GCS_COMPONENT_ID)
        gcs.send(gcs.leg_budgets_encode(1, AGENT_COMPONENT_ID, 0xABC, 3, 0, 3, 0.08,
                                        [10.0] * 3 + [0.0] * 17,
                                        [0.5] * 3 + [0.0] * 17))
        event = await asyncio.wait_for(anext(aiter(link.events())), 2.0)
        assert isinstance(event, MissionBudgets) and len(event.legs) == 3
        await asyncio.sleep(0.2)
        vehicle.serve(0.0)
        [ack] = vehicle.of_type("LEG_BUDGETS_ACK")
        assert (ack.target_system, ack.target_component) == (GCS_SYSTEM_ID, GCS_COMPONENT_ID)
        assert (ack.mission_crc32, ack.next_leg_index) == (0xABC, 3)
    _with_link(body)


def _as(vehicle: FakeVehicle, sender: tuple[int, int], key: SigningKey | None) -> Any:
    """A MAVLink sending as ``sender`` through the fake vehicle's socket, signed with ``key``."""
    mav = d.MAVLink(vehicle.conn, srcSystem=sender[0], srcComponent=sender[1])
    if key is not None:
        secure_link(mav, key, policy="require_signed", link_id=31)
    return mav


def _status(vehicle: FakeVehicle, sender: tuple[int, int], request_id: int,
            key: SigningKey | None = None) -> None:
    gcs = _as(vehicle, sender, key)
    gcs.send(gcs.replan_status_encode(1, AGENT_COMPONENT_ID, request_id,
                                      int(ReplanState.UPLOADED), 14, 0xABC, 50.0, 0))


def _budgets(vehicle: FakeVehicle, sender: tuple[int, int], crc32: int,
             key: SigningKey | None = None) -> None:
    gcs = _as(vehicle, sender, key)
    gcs.send(gcs.leg_budgets_encode(1, AGENT_COMPONENT_ID, crc32, 3, 0, 3, 0.08,
                                    [10.0] * 3 + [0.0] * 17, [0.5] * 3 + [0.0] * 17))


UNTRUSTED = [(77, 77), (GCS_SYSTEM_ID, QGC_COMPONENT_ID)]
UNTRUSTED_IDS = ["77/77", "qgc_255/190"]


@pytest.mark.parametrize("sender", UNTRUSTED, ids=UNTRUSTED_IDS)
def test_a_status_from_another_sender_is_ignored(sender: tuple[int, int]) -> None:
    """REPLAN_STATUS from anyone but the configured GCS is no event: the first event is the
    GCS's own status, sent after it."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        _status(vehicle, sender, 8)
        _status(vehicle, (GCS_SYSTEM_ID, GCS_COMPONENT_ID), 9)
        event = await asyncio.wait_for(anext(aiter(link.events())), 2.0)
        assert isinstance(event, ReplanStatus) and event.request_id == 9
    _with_link(body)


@pytest.mark.parametrize("sender", UNTRUSTED, ids=UNTRUSTED_IDS)
def test_leg_budgets_from_another_sender_are_ignored_and_not_acknowledged(
        sender: tuple[int, int]) -> None:
    """LEG_BUDGETS from anyone but the configured GCS: no event, no LEG_BUDGETS_ACK."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        _budgets(vehicle, sender, 0x111)
        _budgets(vehicle, (GCS_SYSTEM_ID, GCS_COMPONENT_ID), 0xABC)
        event = await asyncio.wait_for(anext(aiter(link.events())), 2.0)
        assert isinstance(event, MissionBudgets) and event.mission_crc32 == 0xABC
        await asyncio.sleep(0.2)
        vehicle.serve(0.0)
        assert [a.mission_crc32 for a in vehicle.of_type("LEG_BUDGETS_ACK")] == [0xABC]
    _with_link(body)


def test_an_untrusted_sender_is_logged_once_at_warning(caplog: pytest.LogCaptureFixture) -> None:
    """Two statuses and a LEG_BUDGETS from 77/77: one WARNING, naming the sender."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        _status(vehicle, (77, 77), 8)
        _status(vehicle, (77, 77), 9)
        _budgets(vehicle, (77, 77), 0x111)
        _status(vehicle, (GCS_SYSTEM_ID, GCS_COMPONENT_ID), 10)
        await asyncio.wait_for(anext(aiter(link.events())), 2.0)
    with caplog.at_level(logging.WARNING, logger="onboard.link.vehicle"):
        _with_link(body)
    warnings = [r.getMessage() for r in caplog.records if "untrusted_sender" in r.getMessage()]
    assert len(warnings) == 1 and "sender=77/77" in warnings[0]


KEY = SigningKey.from_passphrase("agent sender test key", source="test")


def _untrusted_warnings(records: list[logging.LogRecord]) -> list[str]:
    return [r.getMessage() for r in records if "untrusted_sender" in r.getMessage()]


def test_signed_status_and_budgets_from_other_identities_are_refused_and_logged(
        caplog: pytest.LogCaptureFixture) -> None:
    """A correctly signed REPLAN_STATUS from 77/77 and LEG_BUDGETS from 66/66 are no events and
    get no ack; each sender is logged once; the GCS's own signed status is the first event."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        _status(vehicle, (77, 77), 8, KEY)
        _budgets(vehicle, (66, 66), 0x111, KEY)
        _status(vehicle, (GCS_SYSTEM_ID, GCS_COMPONENT_ID), 9, KEY)
        event = await asyncio.wait_for(anext(aiter(link.events())), 2.0)
        assert isinstance(event, ReplanStatus) and event.request_id == 9
        await asyncio.sleep(0.2)
        vehicle.serve(0.0)
        assert vehicle.of_type("LEG_BUDGETS_ACK") == []
    with caplog.at_level(logging.WARNING, logger="onboard.link.vehicle"):
        _with_link(body, key=KEY)
    warnings = _untrusted_warnings(caplog.records)
    assert len(warnings) == 2
    assert "sender=77/77" in warnings[0] and "type=REPLAN_STATUS" in warnings[0]
    assert "sender=66/66" in warnings[1] and "type=LEG_BUDGETS" in warnings[1]
    assert all("signed=True" in w for w in warnings)


@pytest.mark.parametrize("sender", [(1, 77), (2, 1)], ids=["other_component", "other_system"])
def test_a_signed_command_ack_from_anyone_but_the_autopilot_is_refused_and_logged(
        sender: tuple[int, int], caplog: pytest.LogCaptureFixture) -> None:
    """The vehicle never answers; an ACCEPTED ack from another identity does not complete the
    command, which fails after its retries."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        vehicle.ack_result = None
        forger = _as(vehicle, sender, KEY)

        async def forge() -> None:
            for _ in range(10):
                forger.send(forger.command_ack_encode(176, 0, 0, 0, 1, AGENT_COMPONENT_ID))
                await asyncio.sleep(0.05)
        forging = asyncio.create_task(forge())
        with pytest.raises(LinkError, match="no COMMAND_ACK"):
            await link.set_mode(Mode.RTL)
        await forging
    with caplog.at_level(logging.WARNING, logger="onboard.link.vehicle"):
        _with_link(body, key=KEY)
    warnings = _untrusted_warnings(caplog.records)
    assert len(warnings) == 1
    assert f"sender={sender[0]}/{sender[1]}" in warnings[0]
    assert "trusted_autopilot=1/1" in warnings[0]


def test_signed_mission_answers_from_another_component_never_reach_a_download(
        caplog: pytest.LogCaptureFixture) -> None:
    """MISSION_COUNT from 1/77 (signed) while a download waits: not taken; the autopilot's is."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        forger = _as(vehicle, (1, 77), KEY)
        inbox: asyncio.Queue[Any] = asyncio.Queue()
        link._mission_inbox = inbox  # what download_mission installs while it runs
        forger.send(forger.mission_count_encode(1, AGENT_COMPONENT_ID, 99, 0))
        vehicle.mav.send(vehicle.mav.mission_count_encode(1, AGENT_COMPONENT_ID, 3, 0))
        got = await asyncio.wait_for(inbox.get(), 2.0)
        await asyncio.sleep(0.1)
        link._mission_inbox = None
        assert (got.get_srcComponent(), got.count) == (1, 3)
        assert inbox.empty()
    with caplog.at_level(logging.WARNING, logger="onboard.link.vehicle"):
        _with_link(body, key=KEY)
    assert any("sender=1/77" in w and "MISSION_COUNT" in w
               for w in _untrusted_warnings(caplog.records))


def test_a_configured_gcs_identity_is_asked_and_trusted() -> None:
    """gcs 200/201: REPLAN_REQUEST goes to 200/201; a status from 255/195 (the default) is
    ignored, the one from 200/201 is the event."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        link.request_replan(_request(5))
        await asyncio.sleep(0.3)
        [sent] = vehicle.of_type("REPLAN_REQUEST")
        assert (sent.target_system, sent.target_component) == (200, 201)
        _status(vehicle, (GCS_SYSTEM_ID, GCS_COMPONENT_ID), 4)
        _status(vehicle, (200, 201), 5)
        event = await asyncio.wait_for(anext(aiter(link.events())), 2.0)
        assert isinstance(event, ReplanStatus) and event.request_id == 5
    _with_link(body, gcs_ids=(200, 201))


def test_statustext_goes_to_the_vehicle_for_every_ground_station() -> None:
    """send_statustext: STATUSTEXT from 1/191 with the severity and text, on the vehicle link."""
    async def body(link: MavlinkVehicleLink, vehicle: FakeVehicle) -> None:
        link.send_statustext(OperatorText(severity=Severity.WARNING, text="RTL: no plan"))
        await asyncio.sleep(0.2)
        vehicle.serve(0.0)
        [msg] = vehicle.of_type("STATUSTEXT")
        assert (msg.severity, msg.text) == (int(Severity.WARNING), "RTL: no plan")
        assert (msg.get_srcSystem(), msg.get_srcComponent()) == (1, AGENT_COMPONENT_ID)
    _with_link(body)


def test_with_a_gcs_link_replan_messages_go_there() -> None:
    """--gcs URL: REPLAN_REQUEST goes out on the direct link, not through the vehicle."""
    from tests.onboard.integration.wire import gcs_client

    async def main() -> None:
        port, gcs_port = free_udp_port(), free_udp_port()
        gcs = gcs_client(gcs_port)
        link = MavlinkVehicleLink(LinkConfig(connect=f"udpin:127.0.0.1:{port}",
                                             gcs=f"udpout:127.0.0.1:{gcs_port}"), series_cells=4)
        vehicle = FakeVehicle(port)
        try:
            async with asyncio.TaskGroup() as tg:
                tasks = [tg.create_task(link.run()), tg.create_task(vehicle.run())]
                await link.wait_ready(5.0)
                link.request_replan(_request(9))
                await asyncio.sleep(0.3)
                for t in tasks:
                    t.cancel()
            got = []
            while (msg := gcs.recv_msg()) is not None:
                got.append(msg.get_type())
            assert "REPLAN_REQUEST" in got and "HEARTBEAT" in got
            assert not vehicle.of_type("REPLAN_REQUEST")
        finally:
            vehicle.close()
            gcs.close()
    asyncio.run(main())
