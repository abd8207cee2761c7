"""missions/mavlink/connection.py: the URL check, the open with our dialect, the read loop."""

from __future__ import annotations

import asyncio
import random
import socket
import time
from typing import Any

import pytest

from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.connection import MavConnection, check_url
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID

AGENT = (1, AGENT_COMPONENT_ID)
GCS = (GCS_SYSTEM_ID, GCS_COMPONENT_ID)


def _ignore(_: Any) -> None:
    return None


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.parametrize("url", ["udpin:0.0.0.0:14550", "udpout:127.0.0.1:14540",
                                 "udp:127.0.0.1:14540", "tcp:127.0.0.1:5760",
                                 "tcpin:0.0.0.0:5760"])
def test_supported_urls_pass_unchanged(url: str) -> None:
    """Every transport both links accept comes back as given."""
    assert check_url(url) == url


@pytest.mark.parametrize("url", ["serial:/dev/ttyUSB0", "udpin:14550", "udpin:0.0.0.0:99999",
                                 "udpin:0.0.0.0:0", "udpout:127.0.0.1:port"])
def test_unsupported_urls_raise_naming_the_value(url: str) -> None:
    """A typo is a ValueError that quotes the URL, never a hang in pymavlink."""
    with pytest.raises(ValueError, match="connect URL") as info:
        check_url(url)
    assert repr(url) in str(info.value)


def test_a_bad_url_raises_before_any_socket_is_opened() -> None:
    """The constructor checks the URL first (no socket is left behind by a typo)."""
    with pytest.raises(ValueError, match="connect URL"):
        MavConnection("udpin:14550", on_message=_ignore, source_system=1,
                      source_component=AGENT_COMPONENT_ID)


def test_the_connection_speaks_our_dialect() -> None:
    """``mav`` is our dialect's MAVLink with the given source ids (REPLAN_* can be encoded)."""
    port = _free_udp_port()
    link = MavConnection(f"udpin:127.0.0.1:{port}", on_message=_ignore, source_system=AGENT[0],
                         source_component=AGENT[1])
    try:
        assert isinstance(link.mav, mavlink.MAVLink)
        assert (link.mav.srcSystem, link.mav.srcComponent) == AGENT
        assert link.local_port == port
        assert link.signed is False
    finally:
        link.close()


def test_run_hands_each_message_to_the_sink_and_counts_both_ways() -> None:
    """A message sent from one connection reaches the other's sink through ``run``."""
    got: list[Any] = []

    async def scenario() -> None:
        port = _free_udp_port()
        listener = MavConnection(f"udpin:127.0.0.1:{port}", on_message=got.append,
                                 source_system=GCS[0], source_component=GCS[1])
        sender = MavConnection(f"udpout:127.0.0.1:{port}", on_message=_ignore,
                               source_system=AGENT[0], source_component=AGENT[1])
        task = asyncio.create_task(listener.run())
        try:
            for _ in range(200):
                sender.send(sender.mav.heartbeat_encode(18, 8, 0, 0, 4))
                await asyncio.sleep(0.01)
                if got:
                    break
        finally:
            task.cancel()
            with pytest.raises(asyncio.CancelledError):
                await task
            sender.close()
            listener.close()
        assert sender.sent >= 1
        assert listener.received == len(got)

    asyncio.run(scenario())
    assert got, "no message reached the sink"
    assert got[0].get_type() == "HEARTBEAT"
    assert got[0].get_srcSystem() == AGENT[0]


# --- every UDP datagram parsed on its own --------------------------------------------------------

GARBAGE_BYTES = 60_000


class _Peer:
    """A plain UDP socket and an encoder on our dialect: raw datagrams at a listener."""

    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.address = ("127.0.0.1", port)
        self.mav = mavlink.MAVLink(None, srcSystem=AGENT[0], srcComponent=AGENT[1])

    def frame(self, msg: Any) -> bytes:
        return bytes(msg.pack(self.mav))

    def heartbeat(self) -> bytes:
        return self.frame(self.mav.heartbeat_encode(18, 8, 0, 0, 4))

    def replan_status(self, request_id: int) -> bytes:
        return self.frame(mavlink.MAVLink_replan_status_message(
            GCS[0], GCS[1], request_id, 1, 0, 0, 0.0, 0))

    def send(self, datagram: bytes) -> None:
        self.sock.sendto(datagram, self.address)

    def close(self) -> None:
        self.sock.close()


def _listener(got: list[Any], **kwargs: Any) -> MavConnection:
    return MavConnection(f"udpin:127.0.0.1:{_free_udp_port()}", on_message=got.append,
                         source_system=GCS[0], source_component=GCS[1], **kwargs)


def _garbage(rng: random.Random, size: int = GARBAGE_BYTES) -> bytes:
    return rng.randbytes(size)


def _drain_until(link: MavConnection, got: list[Any], count: int, timeout_s: float = 2.0) -> None:
    deadline = time.monotonic() + timeout_s
    while len(got) < count and time.monotonic() < deadline:
        link.drain()
        time.sleep(0.001)


def test_a_good_frame_after_a_garbage_burst_is_handed_on_by_the_next_drain() -> None:
    """100 random 60 KB datagrams, then one HEARTBEAT: the next drain hands it on, in < 100 ms."""
    rng = random.Random(7)
    got: list[Any] = []
    link = _listener(got)
    peer = _Peer(link.local_port or 0)
    try:
        for k in range(98):
            peer.send(_garbage(rng))
            if k % 2:
                link.drain()  # the wakeups the event loop would give the reader
        heartbeats_before = sum(m.get_type() == "HEARTBEAT" for m in got)
        # The last two stay queued in the socket ahead of the good frame (a default receive
        # buffer, about 208 KB, holds three of them).
        for _ in range(2):
            peer.send(_garbage(rng))
        peer.send(peer.heartbeat())
        time.sleep(0.01)  # loopback delivery
        started = time.perf_counter()
        link.drain()
        took_s = time.perf_counter() - started
    finally:
        peer.close()
        link.close()
    assert sum(m.get_type() == "HEARTBEAT" for m in got) == heartbeats_before + 1
    assert took_s < 0.1


def test_the_read_loop_hands_on_a_frame_sent_after_a_burst_within_one_wakeup() -> None:
    """Through ``run``: the HEARTBEAT after 100 garbage datagrams reaches the sink in < 100 ms."""
    rng = random.Random(8)
    got: list[Any] = []

    async def scenario() -> float:
        link = _listener(got)
        peer = _Peer(link.local_port or 0)
        task = asyncio.create_task(link.run())
        try:
            for _ in range(100):
                peer.send(_garbage(rng))
                await asyncio.sleep(0)
            await asyncio.sleep(0.05)
            peer.send(peer.heartbeat())
            sent = time.perf_counter()
            while not any(m.get_type() == "HEARTBEAT" for m in got):
                if time.perf_counter() - sent > 2.0:
                    break
                await asyncio.sleep(0.001)
            return time.perf_counter() - sent
        finally:
            task.cancel()
            with pytest.raises(asyncio.CancelledError):
                await task
            peer.close()
            link.close()

    latency_s = asyncio.run(scenario())
    assert any(m.get_type() == "HEARTBEAT" for m in got)
    assert latency_s < 0.1


def test_good_frames_interleaved_with_garbage_datagrams_all_arrive() -> None:
    rng = random.Random(9)
    got: list[Any] = []
    link = _listener(got)
    peer = _Peer(link.local_port or 0)
    try:
        for request_id in range(20):
            peer.send(_garbage(rng))
            peer.send(peer.replan_status(request_id))
            link.drain()
        _drain_until(link, got, 20)
    finally:
        peer.close()
        link.close()
    assert [m.request_id for m in got if m.get_type() == "REPLAN_STATUS"] == list(range(20))


def test_a_datagram_holding_several_frames_yields_them_all() -> None:
    got: list[Any] = []
    link = _listener(got)
    peer = _Peer(link.local_port or 0)
    try:
        peer.send(peer.heartbeat() + peer.replan_status(1) + peer.replan_status(2))
        _drain_until(link, got, 3)
    finally:
        peer.close()
        link.close()
    assert [m.get_type() for m in got] == ["HEARTBEAT", "REPLAN_STATUS", "REPLAN_STATUS"]


def test_a_truncated_frame_ending_a_datagram_does_not_spoil_the_next_datagram() -> None:
    """The cut frame's header claims more bytes; they are not taken from the next datagram."""
    got: list[Any] = []
    link = _listener(got)
    peer = _Peer(link.local_port or 0)
    try:
        cut = peer.replan_status(1)
        peer.send(peer.heartbeat() + cut[: len(cut) // 2])
        peer.send(peer.replan_status(2))
        _drain_until(link, got, 2)
        time.sleep(0.02)
        link.drain()
    finally:
        peer.close()
        link.close()
    assert [(m.get_type(), getattr(m, "request_id", None)) for m in got] == [
        ("HEARTBEAT", None), ("REPLAN_STATUS", 2)]


def test_garbage_before_a_frame_in_the_same_datagram_does_not_hide_it() -> None:
    """A stray magic byte whose claimed length runs past the frame does not swallow it."""
    got: list[Any] = []
    link = _listener(got)
    peer = _Peer(link.local_port or 0)
    try:
        peer.send(b"\xfd\xff\x00" + b"\x00" * 5 + peer.heartbeat())
        _drain_until(link, got, 1)
    finally:
        peer.close()
        link.close()
    assert [m.get_type() for m in got] == ["HEARTBEAT"]


def test_udpin_answers_the_peer_it_heard_from() -> None:
    """Replies from a udpin link go back to the address a trusted frame came from."""
    from missions.mavlink.peers import PeerPolicy

    got: list[Any] = []
    link = _listener(got, peer_policy=PeerPolicy.of(identities=[AGENT]))
    peer = _Peer(link.local_port or 0)
    peer.sock.settimeout(2.0)
    try:
        peer.send(peer.heartbeat())
        _drain_until(link, got, 1)
        link.send(link.mav.heartbeat_encode(6, 8, 0, 0, 4))
        reply, _ = peer.sock.recvfrom(65535)
    finally:
        peer.close()
        link.close()
    (msg,) = mavlink.MAVLink(None).parse_buffer(bytearray(reply)) or []
    assert msg.get_type() == "HEARTBEAT" and msg.get_srcSystem() == GCS[0]


def test_signed_links_still_refuse_unsigned_frames_and_take_signed_ones() -> None:
    """Per-datagram parsing keeps the verifier in the path: unsigned dropped, signed handed on."""
    from missions.mavlink.signing import SigningKey, secure_link

    key = SigningKey.from_passphrase("connection test key", source="test")
    got: list[Any] = []
    link = _listener(got, signing_key=key)
    peer = _Peer(link.local_port or 0)
    signer = mavlink.MAVLink(None, srcSystem=AGENT[0], srcComponent=AGENT[1])
    secure_link(signer, key, policy="require_signed", link_id=7)
    try:
        peer.send(peer.replan_status(1))  # unsigned: refused
        peer.send(_garbage(random.Random(3)))
        peer.send(bytes(mavlink.MAVLink_replan_status_message(
            GCS[0], GCS[1], 2, 1, 0, 0, 0.0, 0).pack(signer)))
        _drain_until(link, got, 1)
        time.sleep(0.02)
        link.drain()
    finally:
        peer.close()
        link.close()
    assert link.signed
    assert [(m.request_id, m.get_signed()) for m in got] == [(2, True)]


def test_a_tcp_stream_hands_on_every_frame_with_junk_between_and_frames_cut_across_sends() -> None:
    """Through ``run`` on ``tcp:``: all buffered frames per wakeup, junk hiding none of them."""
    got: list[Any] = []
    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    server.bind(("127.0.0.1", 0))
    server.listen(1)
    sender = mavlink.MAVLink(None, srcSystem=AGENT[0], srcComponent=AGENT[1])
    frames = [bytes(mavlink.MAVLink_replan_status_message(
        GCS[0], GCS[1], k, 1, 0, 0, 0.0, 0).pack(sender)) for k in range(30)]
    junk = b"\xfe\xff\x00\x01\x01\x00" + random.Random(5).randbytes(700)
    wire = b"".join(junk + frame for frame in frames)

    async def scenario() -> None:
        link = MavConnection(f"tcp:127.0.0.1:{server.getsockname()[1]}", on_message=got.append,
                             source_system=GCS[0], source_component=GCS[1])
        peer, _ = server.accept()
        task = asyncio.create_task(link.run())
        try:
            for start in range(0, len(wire), 1000):
                peer.sendall(wire[start:start + 1000])
                await asyncio.sleep(0.002)
            deadline = time.monotonic() + 5
            while len(got) < len(frames) and time.monotonic() < deadline:
                await asyncio.sleep(0.01)
        finally:
            task.cancel()
            with pytest.raises(asyncio.CancelledError):
                await task
            peer.close()
            link.close()

    try:
        asyncio.run(scenario())
    finally:
        server.close()
    assert [m.request_id for m in got if m.get_type() == "REPLAN_STATUS"] == list(range(30))


def test_a_signed_link_refuses_unsigned_and_wrongly_signed_frames_before_decoding_them(
        caplog: pytest.LogCaptureFixture) -> None:
    """The frame gate: only the correctly signed frame reaches pymavlink's decode; the other two
    are counted and logged as the verifier would."""
    from missions.mavlink.signing import SigningKey, secure_link, signing_counters

    key = SigningKey.from_passphrase("connection test key", source="test")
    got: list[Any] = []
    link = _listener(got, signing_key=key)
    decoded: list[bytes] = []
    real_decode = link._decoded

    def counting_decode(frame: bytes) -> list[Any]:
        decoded.append(frame)
        return real_decode(frame)

    link._decoded = counting_decode  # type: ignore[method-assign]
    peer = _Peer(link.local_port or 0)
    wrong = mavlink.MAVLink(None, srcSystem=AGENT[0], srcComponent=AGENT[1])
    secure_link(wrong, SigningKey.from_passphrase("another key", source="x"),
                policy="require_signed", link_id=7)
    signer = mavlink.MAVLink(None, srcSystem=AGENT[0], srcComponent=AGENT[1])
    secure_link(signer, key, policy="require_signed", link_id=8)
    status = mavlink.MAVLink_replan_status_message(GCS[0], GCS[1], 3, 1, 0, 0, 0.0, 0)
    try:
        with caplog.at_level("WARNING", logger="missions.mavlink.signing"):
            peer.send(peer.replan_status(1))
            peer.send(bytes(status.pack(wrong)))
            peer.send(bytes(status.pack(signer)))
            _drain_until(link, got, 1)
            time.sleep(0.02)
            link.drain()
    finally:
        peer.close()
        link.close()
    assert [m.request_id for m in got] == [3]
    assert len(decoded) == 1
    counters = signing_counters(link.conn)
    assert (counters.rejected, counters.bad) == (2, 1)
    reasons = [r.getMessage() for r in caplog.records if "refused REPLAN_STATUS" in r.getMessage()]
    assert any("unsigned" in r for r in reasons) and any("bad signature" in r for r in reasons)
