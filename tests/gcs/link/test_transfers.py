"""Verified uploads over loopback to the fake vehicle (MissionServer)."""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
from typing import Any

import pytest

from gcs.link import Dispatcher, MavLink, Router, Target, UploadError, upload_verified
from gcs.link.transfers import RttBook
from gcs.link.connection import check_url
from missions.plan_items import original_mission
from missions.items import Flavour, mission_to_rows, same_mission
from missions.mavlink import uav_replan_dialect as dialect
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID, QGC_COMPONENT_ID
from missions.mavlink.mission_server import MissionServer, ServerConfig, VehicleTimeouts
from missions.mavlink.transfer import MissionResult, ProtocolTimeouts
from missions.scenario import Scenario
from tests.gcs.fakes import FakeVehicle, endpoints, free_udp_port, wait_until

FAST = ProtocolTimeouts(transfer_timeout_s=3.0)
TARGET = Target(system_id=1, component_id=1, source_system=GCS_SYSTEM_ID,
                source_component=GCS_COMPONENT_ID, flavour=Flavour.PX4, timeouts=FAST)


async def _with_router(port: int, body: Any) -> Any:
    disp = Dispatcher()
    link = MavLink(f"udpin:127.0.0.1:{port}", dispatcher=disp, source_system=GCS_SYSTEM_ID,
                   source_component=GCS_COMPONENT_ID)
    router = Router([link], disp)
    heard: list[int] = []
    disp.subscribe("HEARTBEAT", lambda m, _l: heard.append(m.get_srcSystem()))
    task = asyncio.create_task(link.run())
    try:
        await wait_until(lambda: bool(heard), timeout_s=2.0)
        return await body(router)
    finally:
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task
        router.close()


@pytest.mark.integration
def test_upload_is_verified_by_readback(default_scenario: Scenario) -> None:
    """The rows land on the vehicle, readback matches, CRC32 is the rows'."""
    port = free_udp_port()
    vehicle = FakeVehicle(port)
    rows = mission_to_rows(original_mission(default_scenario).mission, Flavour.PX4)
    with endpoints(vehicle):
        done = asyncio.run(_with_router(port, lambda r: upload_verified(r, rows, TARGET)))
        stored = vehicle.stored()
    assert done.attempts == 1 and len(stored) == len(rows)
    assert same_mission(stored, rows, Flavour.PX4)


@pytest.mark.integration
def test_a_vehicle_that_keeps_other_rows_fails_verification(default_scenario: Scenario) -> None:
    """A vehicle that ACKs but stores something else is caught by the readback."""
    port = free_udp_port()
    vehicle = FakeVehicle(port)
    rows = mission_to_rows(original_mission(default_scenario).mission, Flavour.PX4)
    real = vehicle.server._replace  # noqa: SLF001

    def tamper(mission_type: int, got: tuple, by: Any, now_s: float) -> None:
        real(mission_type, got[:-1], by, now_s)

    vehicle.server._replace = tamper  # type: ignore[method-assign]  # noqa: SLF001
    with endpoints(vehicle), pytest.raises(UploadError, match="readback differs"):
        asyncio.run(_with_router(port, lambda r: upload_verified(r, rows, TARGET)))


@pytest.mark.integration
def test_no_answer_times_out_with_an_upload_error(default_scenario: Scenario) -> None:
    """Nobody serving the mission protocol: retries run out on wall time, UploadError."""
    port = free_udp_port()
    vehicle = FakeVehicle(port)
    vehicle.on_message = lambda msg, now_s: []  # type: ignore[method-assign]
    rows = mission_to_rows(original_mission(default_scenario).mission, Flavour.PX4)
    with endpoints(vehicle), pytest.raises(UploadError, match="timeout"):
        asyncio.run(_with_router(port, lambda r: upload_verified(r, rows, TARGET)))


@pytest.mark.integration
def test_the_round_trip_measured_by_one_upload_is_kept_for_the_next(
        default_scenario: Scenario) -> None:
    """Two uploads with one RttBook (as gcs serve keeps it per vehicle): the first starts at the
    initial 1 s timeout and measures the loopback round trip; the second starts from that
    estimate and adds measurements to it; round_trip_s reports the smoothed value."""
    port = free_udp_port()
    vehicle = FakeVehicle(port)
    rows = mission_to_rows(original_mission(default_scenario).mission, Flavour.PX4)
    book = RttBook(FAST)
    seen: list[tuple[int, float, float]] = []

    async def body(router: Router) -> None:
        assert not book.get(1).measured and book.get(1).rto_s == 1.0
        for _ in range(2):
            done = await upload_verified(router, rows, TARGET, rtts=book)
            estimate = book.get(1)
            seen.append((estimate.samples, estimate.srtt_s, done.round_trip_s))

    with endpoints(vehicle):
        asyncio.run(_with_router(port, body))
    (first, srtt1, reported1), (second, _, reported2) = seen
    assert 0 < first < second
    assert 0.0 < srtt1 < 0.5 and reported1 == srtt1 and 0.0 < reported2 < 0.5
    assert not book.get(2).measured  # another vehicle's link is its own


class BusyVehicle(FakeVehicle):
    """A PX4-like vehicle on which QGroundControl (255/190) began an upload of its own just
    before ours arrived and then went quiet: the vehicle answers our COUNTs MAV_MISSION_ERROR
    until it abandons QGC's upload (after 1 s of silence here)."""

    def __init__(self, gcs_port: int) -> None:
        super().__init__(gcs_port)
        self.server = MissionServer(ServerConfig.for_flavour(
            Flavour.PX4, system_id=1, component_id=1, timeouts=VehicleTimeouts(protocol_s=1.0)))
        self.refusals: list[int] = []

    def on_message(self, msg: Any, now_s: float) -> list[Any]:
        if msg.get_type() == "MISSION_COUNT" and not self.refusals and not self.uploads:
            qgc = dialect.MAVLink(None, srcSystem=255, srcComponent=QGC_COMPONENT_ID)
            count = qgc.mission_count_encode(1, 1, 3, 0)
            count.pack(qgc)
            self.server.on_message(count, now_s)
        out = super().on_message(msg, now_s)
        self.refusals += [int(m.type) for m in out
                          if m.get_type() == "MISSION_ACK" and int(m.type) != 0]
        return out


@pytest.mark.integration
def test_a_vehicle_busy_with_another_clients_upload_is_asked_again(
        default_scenario: Scenario) -> None:
    """MAV_MISSION_ERROR while QGC's upload is in progress is "not now": the uploader pauses,
    asks again, and its mission is verified once the vehicle is free."""
    port = free_udp_port()
    vehicle = BusyVehicle(port)
    rows = mission_to_rows(original_mission(default_scenario).mission, Flavour.PX4)
    target = dataclasses.replace(TARGET, timeouts=ProtocolTimeouts(transfer_timeout_s=10.0))
    with endpoints(vehicle):
        done = asyncio.run(_with_router(port, lambda r: upload_verified(r, rows, target)))
        stored = vehicle.stored()
    assert vehicle.refusals and set(vehicle.refusals) == {MissionResult.ERROR}
    assert done.attempts == len(vehicle.refusals) + 1
    assert same_mission(stored, rows, Flavour.PX4)


@pytest.mark.integration
def test_a_vehicle_with_no_room_for_the_mission_is_not_asked_again(
        default_scenario: Scenario) -> None:
    """MAV_MISSION_NO_SPACE refuses the mission itself: one attempt, UploadError naming it."""
    port = free_udp_port()
    vehicle = FakeVehicle(port)
    vehicle.server = MissionServer(ServerConfig.for_flavour(Flavour.PX4, system_id=1,
                                                            component_id=1, max_items=3))
    rows = mission_to_rows(original_mission(default_scenario).mission, Flavour.PX4)
    with endpoints(vehicle), pytest.raises(UploadError, match="NO_SPACE"):
        asyncio.run(_with_router(port, lambda r: upload_verified(r, rows, TARGET)))


@pytest.mark.parametrize("url", ["udpin:0.0.0.0:14550", "udpout:127.0.0.1:14540",
                                 "tcp:127.0.0.1:5760"])
def test_supported_urls(url: str) -> None:
    """The transports the README names."""
    assert check_url(url) == url


@pytest.mark.parametrize("url", ["serial:/dev/ttyUSB0", "udpin:14550", "udpin:0.0.0.0:99999"])
def test_unsupported_urls_are_rejected_naming_the_value(url: str) -> None:
    """A typo in --connect is a clear error, not a hang."""
    with pytest.raises(ValueError, match="connect URL"):
        check_url(url)
