"""Link URLs, datagram parsing, and whom a link answers."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from missions.items import Flavour
from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.signing import SigningKey, secure_link
from missions.scenario import Scenario
from mavlink_sim.endpoint.links import LinkSpec, UdpLink, new_parser, parse_datagram
from mavlink_sim.endpoint.vehicle_endpoint import VehicleEndpoint
from mavlink_sim.vehicle.model import SimVehicle
from mavlink_sim.vehicle.world import world_for


@pytest.mark.parametrize(("url", "mode", "port"), [("udpout:127.0.0.1:14550", "udpout", 14550),
                                                    ("udpin://0.0.0.0:14560", "udpin", 14560)])
def test_link_urls_parse(url: str, mode: str, port: int) -> None:
    """udpout and udpin URLs, with or without //."""
    spec = LinkSpec.parse(url, name="x")
    assert (spec.mode, spec.port) == (mode, port)


@pytest.mark.parametrize("url", ["tcp:127.0.0.1:5760", "udpout:127.0.0.1", "udpin:h:port",
                                 "udpout:127.0.0.1:0", "udpin:127.0.0.1:70000"])
def test_bad_link_urls_name_the_problem(url: str) -> None:
    """Anything else is a ValueError that quotes the URL."""
    with pytest.raises(ValueError, match="link"):
        LinkSpec.parse(url, name="x")


def _frame() -> bytes:
    class Sink:
        buf = b""

        def write(self, b: bytes) -> None:
            Sink.buf = bytes(b)
    mav = mavlink.MAVLink(Sink(), srcSystem=GCS_SYSTEM_ID, srcComponent=GCS_COMPONENT_ID)
    mav.send(mav.heartbeat_encode(6, 8, 0, 0, 0))
    return Sink.buf


def test_garbage_datagram_does_not_swallow_the_next_frame() -> None:
    """A datagram ending in a half frame does not eat the start of the next good one."""
    parser = new_parser()
    good = _frame()
    assert parse_datagram(parser, b"\x00\xfd\x20" + good[:5]) == []
    assert [m.get_type() for m in parse_datagram(parser, good)] == ["HEARTBEAT"]


# --- whom a link answers (missions/mavlink/peers.py) -------------------------------------------

class _Transport:
    """Stands in for the datagram transport: records (datagram, address) sent."""

    def __init__(self) -> None:
        self.sent: list[tuple[bytes, tuple[str, int]]] = []

    def sendto(self, data: bytes, addr: tuple[str, int]) -> None:
        self.sent.append((bytes(data), addr))

    def is_closing(self) -> bool:
        return False

    def to(self, addr: tuple[str, int]) -> list[bytes]:
        return [d for d, a in self.sent if a == addr]


class _Clock:
    now_s = 0.0

    def __call__(self) -> float:
        return self.now_s


def _listening_endpoint(scenario: Scenario, *, key: SigningKey | None
                        ) -> tuple[VehicleEndpoint, UdpLink, _Transport, _Clock]:
    clock = _Clock()
    link = UdpLink(LinkSpec.parse("udpin:127.0.0.1:0", name="gcs"), peer_clock=clock)
    transport = _Transport()
    link.connection_made(transport)  # type: ignore[arg-type]
    vehicle = SimVehicle(world_for(scenario, gust_sigma_m_s=0.0, fault=False),
                         rng=np.random.default_rng(0))
    ep = VehicleEndpoint(vehicle, system_id=1, flavour=Flavour.PX4, links=[link],
                         unix_start_us=0, signing_key=key)
    return ep, link, transport, clock


def _pack(ids: tuple[int, int], msg_of: Any, key: SigningKey | None = None) -> bytes:
    mav = mavlink.MAVLink(None, srcSystem=ids[0], srcComponent=ids[1])
    if key is not None:
        secure_link(mav, key, policy="require_signed", link_id=7)
    return bytes(msg_of(mav).pack(mav))


def _requests(mav: mavlink.MAVLink) -> list[Any]:
    return [mav.ping_encode(1, 0, 0, 0), mav.mission_request_list_encode(1, 1, 0),
            mav.command_long_encode(1, 1, 512, 0, 242, 0, 0, 0, 0, 0, 0)]


KEY = SigningKey.from_passphrase("sim peer test key", source="test")
WRONG_KEY = SigningKey.from_passphrase("not the sim's key", source="test-wrong")
STRANGER, GCS = ("127.0.0.1", 40001), ("127.0.0.1", 40002)


def test_a_signed_sim_link_answers_nothing_to_unsigned_or_wrongly_signed_requests(
        default_scenario: Scenario) -> None:
    """PING, MISSION_REQUEST_LIST and COMMAND_LONG draw answers only for a signed sender."""
    ep, _, transport, _ = _listening_endpoint(default_scenario, key=KEY)
    for k in range(3):
        for key in (None, WRONG_KEY):
            _deliver(ep, _pack((GCS_SYSTEM_ID, GCS_COMPONENT_ID),
                     lambda m, k=k: _requests(m)[k], key),
                     STRANGER)
        ep.heartbeat()
    assert transport.to(STRANGER) == []
    for k in range(3):
        _deliver(ep, _pack((GCS_SYSTEM_ID, GCS_COMPONENT_ID),
                 lambda m, k=k: _requests(m)[k], KEY),
                 GCS)
    kinds = {m.get_type() for m in _decoded(transport.to(GCS), KEY)}
    assert {"COMMAND_ACK", "MISSION_COUNT"} <= kinds
    assert transport.to(STRANGER) == []


def test_an_unsigned_sim_link_answers_ground_stations_and_agents_not_other_identities(
        default_scenario: Scenario) -> None:
    ep, _, transport, _ = _listening_endpoint(default_scenario, key=None)
    for request in range(3):
        _deliver(ep, _pack((77, 77), lambda m, k=request: _requests(m)[k]),
                 STRANGER)
    assert transport.to(STRANGER) == []
    _deliver(ep, _pack((GCS_SYSTEM_ID, GCS_COMPONENT_ID),
             lambda m: m.mission_request_list_encode(1, 1, 0)),
             GCS)
    assert [m.get_type() for m in _decoded(transport.to(GCS), None)] == ["MISSION_COUNT"]


def test_a_sim_peer_silent_for_ten_seconds_is_no_longer_answered(
        default_scenario: Scenario) -> None:
    ep, _, transport, clock = _listening_endpoint(default_scenario, key=KEY)
    _deliver(ep, _pack((GCS_SYSTEM_ID, GCS_COMPONENT_ID),
             lambda m: m.heartbeat_encode(6, 8, 0, 0, 0), KEY),
             GCS)
    ep.heartbeat()
    assert len(transport.to(GCS)) == 1
    clock.now_s += 10.5
    ep.heartbeat()
    assert len(transport.to(GCS)) == 1


def _deliver(ep: VehicleEndpoint, data: bytes, address: tuple[str, int]) -> None:
    """As the simulator's receiver task: the datagram through the link's inbox to the endpoint."""
    link = _link_of(ep)
    link.datagram_received(data, address)
    got, sender = link.inbox.get_nowait()
    ep.on_datagram(link, got, 0.0, address=sender)


def _link_of(ep: VehicleEndpoint) -> UdpLink:
    (link,) = ep.links
    return link


def _decoded(datagrams: list[bytes], key: SigningKey | None) -> list[Any]:
    parser = new_parser()
    if key is not None:
        secure_link(parser, key, policy="require_signed", link_id=8, sign_outgoing=False)
    return [m for d in datagrams for m in parse_datagram(parser, d)]
