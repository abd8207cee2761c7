"""missions/mavlink/peers.py and the listening links that use it: who gets answered, for how long.

Over real UDP on 127.0.0.1 for MavConnection (the GCS's and the agent's links); the peer clock is
injected, so "silent for 10 s" takes no 10 s.
"""

from __future__ import annotations

import random
import socket
import time
from typing import Any

import pytest

from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.connection import MavConnection
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.peers import ANY, PeerPolicy, PeerTable, parse_address, parse_identity
from missions.mavlink.signing import SigningKey, secure_link

KEY = SigningKey.from_passphrase("peer test key", source="test")
WRONG = SigningKey.from_passphrase("another key entirely", source="test-wrong")
AGENT = (1, AGENT_COMPONENT_ID)
GCS = (GCS_SYSTEM_ID, GCS_COMPONENT_ID)


class Clock:
    def __init__(self) -> None:
        self.now_s = 100.0

    def __call__(self) -> float:
        return self.now_s


class _Msg:
    """Just what PeerTable reads of a decoded message."""

    def __init__(self, system: int, component: int, *, signed: bool) -> None:
        self._ids, self._signed = (system, component), signed

    def get_srcSystem(self) -> int:  # noqa: N802 (pymavlink's name)
        return self._ids[0]

    def get_srcComponent(self) -> int:  # noqa: N802
        return self._ids[1]

    def get_signed(self) -> bool:
        return self._signed


# --- the table ---------------------------------------------------------------------------------

def test_on_a_signed_link_only_a_verified_signature_makes_a_peer() -> None:
    table = PeerTable(PeerPolicy(), signed=True, clock=Clock())
    assert not table.heard(("127.0.0.1", 1), _Msg(*AGENT, signed=False))
    assert table.targets() == []
    assert table.heard(("127.0.0.1", 2), _Msg(*AGENT, signed=True))
    assert table.targets() == [("127.0.0.1", 2)]
    assert (table.admitted, table.ignored) == (1, 1)


def test_on_an_unsigned_link_only_a_configured_identity_makes_a_peer() -> None:
    policy = PeerPolicy.of(identities=((ANY, AGENT_COMPONENT_ID),))
    table = PeerTable(policy, signed=False, clock=Clock())
    assert not table.heard(("127.0.0.1", 1), _Msg(77, 77, signed=False))
    assert table.heard(("127.0.0.1", 2), _Msg(9, AGENT_COMPONENT_ID, signed=False))
    assert table.targets() == [("127.0.0.1", 2)]


def test_a_peer_silent_for_ten_seconds_is_forgotten_and_one_heard_again_is_kept() -> None:
    clock = Clock()
    table = PeerTable(PeerPolicy(), signed=True, clock=clock)
    quiet, talking = ("127.0.0.1", 1), ("127.0.0.1", 2)
    table.heard(quiet, _Msg(*AGENT, signed=True))
    table.heard(talking, _Msg(*GCS, signed=True))
    clock.now_s += 9.0
    table.heard(talking, _Msg(*GCS, signed=True))
    assert set(table.targets()) == {quiet, talking}
    clock.now_s += 1.5  # quiet: 10.5 s silent; talking: 1.5 s
    assert table.targets() == [talking]
    assert table.forgotten == 1
    clock.now_s += 10.5
    assert table.targets() == []


def test_a_configured_address_is_answered_without_being_heard_and_never_forgotten() -> None:
    clock = Clock()
    table = PeerTable(PeerPolicy.of(addresses=[("127.0.0.1", 14550)]), signed=True, clock=clock)
    assert table.targets() == [("127.0.0.1", 14550)]
    clock.now_s += 1e6
    assert table.targets() == [("127.0.0.1", 14550)]


def test_the_table_is_bounded_and_evicts_the_longest_silent_peer() -> None:
    clock = Clock()
    table = PeerTable(PeerPolicy(max_peers=3), signed=True, clock=clock)
    for port in range(1, 5):
        table.heard(("127.0.0.1", port), _Msg(*AGENT, signed=True))
        clock.now_s += 0.1
    assert sorted(p for _, p in table.targets()) == [2, 3, 4]


@pytest.mark.parametrize("text", ["14550", "host:", ":1", "h:0", "h:70000", "h:x"])
def test_bad_peer_addresses_name_the_value(text: str) -> None:
    with pytest.raises(ValueError, match="peer address"):
        parse_address(text)


# --- on a real listening link ------------------------------------------------------------------

def _port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class _Sender:
    """A plain UDP socket packing frames as ``ids``, signed with ``key`` when given."""

    def __init__(self, port: int, ids: tuple[int, int] = AGENT, key: SigningKey | None = None,
                 link_id: int = 7) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.to = ("127.0.0.1", port)
        self.mav = mavlink.MAVLink(None, srcSystem=ids[0], srcComponent=ids[1])
        if key is not None:
            secure_link(self.mav, key, policy="require_signed", link_id=link_id)

    def send_heartbeat(self) -> None:
        self.sock.sendto(bytes(self.mav.heartbeat_encode(18, 8, 0, 0, 4).pack(self.mav)),
                         self.to)

    def received(self) -> list[bytes]:
        out: list[bytes] = []
        while True:
            try:
                out.append(self.sock.recv(65535))
            except BlockingIOError:
                return out

    def close(self) -> None:
        self.sock.close()


def _exchange(link: MavConnection, senders: list[_Sender], *, got: list[Any]) -> None:
    """Every sender says hello; the link drains and then sends one heartbeat."""
    for s in senders:
        s.send_heartbeat()
    deadline = time.monotonic() + 2.0
    while len(got) < len(senders) and time.monotonic() < deadline:
        link.drain()
        time.sleep(0.002)
    link.send(link.mav.heartbeat_encode(6, 8, 0, 0, 4))
    time.sleep(0.05)  # loopback delivery


def test_a_signed_link_answers_a_correctly_signed_sender_and_nobody_else() -> None:
    """Unsigned, wrongly signed and garbage senders get nothing back; the signed one does."""
    got: list[Any] = []
    link = MavConnection(f"udpin:127.0.0.1:{_port()}", on_message=got.append,
                         source_system=GCS[0], source_component=GCS[1], signing_key=KEY)
    port = link.local_port or 0
    good, unsigned, wrong = _Sender(port, key=KEY), _Sender(port), _Sender(port, key=WRONG)
    garbage = _Sender(port)
    try:
        garbage.sock.sendto(random.Random(1).randbytes(2000), garbage.to)
        _exchange(link, [good, unsigned, wrong], got=got)
        answers = {name: s.received() for name, s in (
            ("good", good), ("unsigned", unsigned), ("wrong", wrong), ("garbage", garbage))}
    finally:
        for s in (good, unsigned, wrong, garbage):
            s.close()
        link.close()
    assert len(answers["good"]) == 1
    assert answers["unsigned"] == answers["wrong"] == answers["garbage"] == []
    assert link.peers is not None and link.peers.ignored == 0  # the refused never got that far


def test_an_unsigned_link_answers_a_configured_identity_and_a_configured_address() -> None:
    got: list[Any] = []
    listener_port = _port()
    configured = _Sender(listener_port, ids=(77, 77))  # an identity nobody trusts, but its address
    policy = PeerPolicy.of(identities=[AGENT], addresses=[configured.sock.getsockname()])
    link = MavConnection(f"udpin:127.0.0.1:{listener_port}", on_message=got.append,
                         source_system=GCS[0], source_component=GCS[1], peer_policy=policy)
    agent, stranger = _Sender(listener_port), _Sender(listener_port, ids=(77, 78))
    try:
        _exchange(link, [agent, stranger], got=got)
        answers = {"agent": agent.received(), "stranger": stranger.received(),
                   "configured": configured.received()}
    finally:
        for s in (agent, stranger, configured):
            s.close()
        link.close()
    assert len(got) == 2  # both frames are read; only who is answered differs
    assert len(answers["agent"]) == 1 and len(answers["configured"]) == 1
    assert answers["stranger"] == []


def test_a_link_stops_answering_a_peer_silent_for_ten_seconds() -> None:
    got: list[Any] = []
    clock = Clock()
    link = MavConnection(f"udpin:127.0.0.1:{_port()}", on_message=got.append,
                         source_system=GCS[0], source_component=GCS[1], signing_key=KEY,
                         peer_clock=clock)
    peer = _Sender(link.local_port or 0, key=KEY)
    try:
        _exchange(link, [peer], got=got)
        first = peer.received()
        clock.now_s += 10.5
        link.send(link.mav.heartbeat_encode(6, 8, 0, 0, 4))
        time.sleep(0.05)
        after_silence = peer.received()
    finally:
        peer.close()
        link.close()
    assert len(first) == 1
    assert after_silence == []


def test_an_operators_addresses_and_identities_add_to_a_policy() -> None:
    base = PeerPolicy.of(identities=((ANY, 1),))
    policy = base.with_configured(addresses=["192.168.1.20:14550"], identities=["0:158", "7:0"])
    assert policy.addresses == {("192.168.1.20", 14550)}
    assert policy.trusts_identity(3, 1) and policy.trusts_identity(9, 158)
    assert policy.trusts_identity(7, 42) and not policy.trusts_identity(8, 42)


@pytest.mark.parametrize("text", ["158", "1:256", "a:1", "1:-1", ""])
def test_bad_peer_identities_name_the_value(text: str) -> None:
    with pytest.raises(ValueError, match="SYSID:COMPID"):
        parse_identity(text)
