"""The UDP impairment proxy: its pure decisions, then real datagrams on 127.0.0.1."""

from __future__ import annotations

import asyncio
import random
import socket
import time
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from typing import Any

import pytest

from bench.bench_lossy import run_level, same_rows
from mavlink_sim.impair.proxy import Impairer, Impairment, ImpairmentProxy, sent_by_s
from missions.mavlink import uav_replan_dialect as mavlink
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.mission_server import MissionServer, ServerConfig


def fates(seed: int, imp: Impairment, n: int = 300) -> list[list[tuple[float, bytes]]]:
    impairer = Impairer(imp, random.Random(seed))
    return [impairer.process(i.to_bytes(4, "little") * 4) for i in range(n)]


MIXED = Impairment(drop_p=0.2, duplicate_p=0.1, reorder_p=0.1, corrupt_p=0.1, delay_ms=2.0,
                   jitter_ms=3.0)


# --- the pure part --------------------------------------------------------------------------
def test_same_seed_same_impairment() -> None:
    """Two impairers with one seed treat every datagram alike; another seed differs."""
    assert fates(5, MIXED) == fates(5, MIXED)
    assert fates(5, MIXED) != fates(6, MIXED)


def test_clean_impairment_passes_every_datagram_untouched() -> None:
    """The default Impairment forwards each datagram once, at once, unchanged."""
    impairer = Impairer(Impairment(), random.Random(0))
    assert all(impairer.process(b"abc") == [(0.0, b"abc")] for _ in range(50))


def test_drop_probability_is_honoured() -> None:
    """30% drop loses close to 30% of 3000 datagrams, and counts them."""
    impairer = Impairer(Impairment(drop_p=0.3), random.Random(1))
    lost = sum(not impairer.process(b"x") for _ in range(3000))
    assert 0.27 < lost / 3000 < 0.33 and impairer.counters().dropped == lost


def test_duplicate_sends_two_copies() -> None:
    """duplicate_p=1: every datagram goes out twice."""
    impairer = Impairer(Impairment(duplicate_p=1.0), random.Random(0))
    assert [d for _, d in impairer.process(b"a")] == [b"a", b"a"]
    assert impairer.counters().duplicated == 1


def test_reorder_releases_the_held_datagram_after_the_next() -> None:
    """reorder_p=1: the first is held and goes out right after the second."""
    impairer = Impairer(Impairment(reorder_p=1.0), random.Random(0))
    assert impairer.process(b"first") == [] and impairer.holding
    assert [d for _, d in impairer.process(b"second")] == [b"second", b"first"]


def test_corrupt_flips_one_byte_and_mavlink_rejects_it() -> None:
    """A corrupted HEARTBEAT differs in exactly one byte and never decodes as a known message.

    A flip in the message id can turn it into an id no dialect knows: pymavlink then returns
    MAVLink_unknown (it has no CRC extra to check), which every handler ignores.
    """
    tx = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    frame = bytes(mavlink.MAVLink_heartbeat_message(2, 12, 0, 0, 4, 3).pack(tx))
    impairer = Impairer(Impairment(corrupt_p=1.0), random.Random(3))
    for _ in range(100):
        [(_, bad)] = impairer.process(frame)
        assert sum(a != b for a, b in zip(frame, bad)) == 1
        rx = mavlink.MAVLink(None, srcSystem=GCS_SYSTEM_ID, srcComponent=GCS_COMPONENT_ID)
        rx.robust_parsing = True
        decoded = [m for m in rx.parse_buffer(bytearray(bad)) or []
                   if m.get_type() != "BAD_DATA" and not isinstance(m, mavlink.MAVLink_unknown)]
        assert decoded == []


def test_delay_is_fixed_plus_jitter() -> None:
    """Every copy waits delay_ms plus 0..jitter_ms."""
    impairer = Impairer(Impairment(delay_ms=10.0, jitter_ms=5.0), random.Random(0))
    delays = [e[0] for _ in range(200) for e in impairer.process(b"d")]
    assert min(delays) >= 0.010 and max(delays) <= 0.015 and max(delays) - min(delays) > 0.003


@pytest.mark.parametrize("kwargs", [{"drop_p": 1.5}, {"corrupt_p": -0.1},
                                    {"delay_ms": float("nan")}, {"jitter_ms": 1e6}])
def test_invalid_impairments_are_refused(kwargs: dict[str, float]) -> None:
    """Probabilities outside 0..1 and non-finite or huge delays raise ValueError."""
    with pytest.raises(ValueError):
        Impairment(**kwargs)


@pytest.mark.parametrize("address", [("0.0.0.0", 0), ("10.1.2.3", 5000), ("example.com", 1)])
def test_proxy_refuses_non_loopback_addresses(address: tuple[str, int]) -> None:
    """Listening or forwarding anywhere but loopback is refused."""
    with pytest.raises(ValueError, match="loopback"):
        ImpairmentProxy(target=address)
    with pytest.raises(ValueError, match="loopback"):
        ImpairmentProxy(target=("127.0.0.1", 9), listen=address)


# --- real datagrams -------------------------------------------------------------------------
class _Echo(asyncio.DatagramProtocol):
    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self.transport: Any = transport
        self.seen: list[bytes] = []

    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        self.seen.append(data)
        self.transport.sendto(b"echo:" + data, addr)


@asynccontextmanager
async def echo_server() -> AsyncIterator[tuple[int, _Echo]]:
    loop = asyncio.get_running_loop()
    transport, proto = await loop.create_datagram_endpoint(_Echo, local_addr=("127.0.0.1", 0))
    try:
        yield transport.get_extra_info("sockname")[1], proto
    finally:
        transport.close()


def client_socket() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.setblocking(False)
    return s


async def collect(sock: socket.socket, *, wait_s: float,
                  until: Callable[[list[bytes]], bool] = lambda _: False) -> list[bytes]:
    got: list[bytes] = []
    end = time.monotonic() + wait_s
    while time.monotonic() < end and not until(got):
        try:
            got.append(sock.recv(65535))
        except BlockingIOError:
            await asyncio.sleep(0.002)
    return got


async def _round_trip(imp: Impairment, *, seed: int, n: int) -> tuple[list[bytes], Any]:
    async with echo_server() as (port, _), ImpairmentProxy(
            target=("127.0.0.1", port), to_target=imp, to_client=imp, seed=seed) as proxy:
        with client_socket() as s:
            for i in range(n):
                s.sendto(b"%04d" % i, proxy.address)
                if i % 50 == 49:
                    await asyncio.sleep(0.005)  # stay below the socket buffers
            got = await collect(s, wait_s=0.5, until=lambda g: len(g) >= n)
        return got, proxy.counters()


@pytest.mark.integration
def test_proxy_forwards_both_ways_and_counts() -> None:
    """Without impairment every datagram reaches the target and its reply reaches the client."""
    got, c = asyncio.run(_round_trip(Impairment(), seed=0, n=20))
    assert sorted(got) == [b"echo:%04d" % i for i in range(20)]
    assert (c.to_target.received, c.to_target.forwarded, c.to_client.forwarded) == (20, 20, 20)
    assert c.clients == 1


@pytest.mark.integration
def test_proxy_loss_is_reproducible_for_a_seed() -> None:
    """30% loss each way over sockets: the same replies survive for the same seed."""
    imp = Impairment(drop_p=0.3)
    first, c = asyncio.run(_round_trip(imp, seed=11, n=400))
    second, _ = asyncio.run(_round_trip(imp, seed=11, n=400))
    assert sorted(first) == sorted(second)
    assert 0.42 < len(first) / 400 < 0.56  # (1 - 0.3)^2 = 0.49
    assert c.to_target.dropped + c.to_target.forwarded == 400


@pytest.mark.integration
def test_held_datagram_is_released_when_nothing_follows() -> None:
    """reorder_p=1 and a single datagram: it still arrives, after the hold time."""

    async def run() -> float:
        imp = Impairment(reorder_p=1.0, reorder_hold_max_ms=40.0)
        async with echo_server() as (port, _), ImpairmentProxy(
                target=("127.0.0.1", port), to_target=imp, seed=0) as proxy:
            with client_socket() as s:
                t0 = time.monotonic()
                s.sendto(b"only", proxy.address)
                got = await collect(s, wait_s=0.5, until=lambda g: bool(g))
                assert got == [b"echo:only"]
                return time.monotonic() - t0

    assert asyncio.run(run()) >= 0.035


@pytest.mark.integration
def test_delay_holds_datagrams_back() -> None:
    """A 30 ms delay each way makes a round trip take at least 60 ms."""

    async def run() -> float:
        imp = Impairment(delay_ms=30.0)
        async with echo_server() as (port, _), ImpairmentProxy(
                target=("127.0.0.1", port), to_target=imp, to_client=imp) as proxy:
            with client_socket() as s:
                t0 = time.monotonic()
                s.sendto(b"slow", proxy.address)
                assert await collect(s, wait_s=0.5, until=lambda g: bool(g)) == [b"echo:slow"]
                return time.monotonic() - t0

    assert asyncio.run(run()) >= 0.058


@pytest.mark.integration
def test_each_client_gets_its_own_path_to_the_target() -> None:
    """Two clients: the target sees two peers and each client gets only its own replies."""

    async def run() -> tuple[list[bytes], list[bytes], int]:
        async with echo_server() as (port, _), ImpairmentProxy(
                target=("127.0.0.1", port)) as proxy:
            with client_socket() as a, client_socket() as b:
                a.sendto(b"from-a", proxy.address)
                b.sendto(b"from-b", proxy.address)
                got_a = await collect(a, wait_s=0.3, until=lambda g: bool(g))
                got_b = await collect(b, wait_s=0.3, until=lambda g: bool(g))
                return got_a, got_b, proxy.counters().clients

    got_a, got_b, clients = asyncio.run(run())
    assert (got_a, got_b, clients) == ([b"echo:from-a"], [b"echo:from-b"], 2)


@pytest.mark.integration
def test_uploads_through_30_percent_loss_complete_and_never_mix() -> None:
    """Three 16-item uploads with readback at 30% loss each way with duplicates and reordering,
    at the shipped settings: all are verified; the vehicle only ever holds the old or the new
    mission, never a part or a blend."""
    extra = Impairment(duplicate_p=0.05, reorder_p=0.05, corrupt_p=0.02)
    r = asyncio.run(run_level(loss=0.3, n=3, seed=3, n_items=16, extra=extra, slack_s=10.0,
                              key=None))
    assert r.ok_within_bound == 3 and r.violations == 0 and r.integrity_checks >= 9


def test_held_datagram_goes_after_the_one_that_overtook_it_despite_jitter() -> None:
    """With jitter, the released datagram is still scheduled after the one that overtook it."""
    imp = Impairment(reorder_p=0.5, delay_ms=1.0, jitter_ms=20.0)
    impairer = Impairer(imp, random.Random(2))
    releases = 0
    for i in range(300):
        out = impairer.process(b"%03d" % i)
        if len(out) == 2:
            (d_next, _), (d_held, _) = out
            assert d_held > d_next
            releases += 1
    assert releases > 50


# --- found through the proxy (bench_lossy, default timeouts, 30% loss) ----------------------
def test_a_new_upload_whose_count_is_lost_never_blends_into_an_abandoned_one() -> None:
    """Upload B stops after two items; upload A's COUNT is lost, so the vehicle's re-request of
    B's item 2 reaches A's client. The vehicle must end with the old mission or A, never
    B0 B1 A2 ... A5."""
    from missions.mavlink.mission_client import UploadClient
    from tests.missions.mavlink.conftest import make_rows
    from tests.missions.mavlink.wire import Bus

    old, a, b = (make_rows(n, lat0_deg=lat) for n, lat in ((4, 40.0), (6, 47.0), (6, 48.0)))
    server = MissionServer(ServerConfig())
    server.load(0, old)
    items_sent = [0]

    def lose_b_after_two_items(src: str, msg: Any) -> bool:
        if src == "gcs" and msg.get_type() == "MISSION_ITEM_INT":
            items_sent[0] += 1
            return items_sent[0] > 2
        return False

    bus = Bus(drop=lose_b_after_two_items)
    bus.add("vehicle", server, system=1, component=1)

    def client(rows: list[Any]) -> UploadClient:
        return UploadClient(rows, target_system=1, target_component=1, source_system=GCS_SYSTEM_ID,
                            source_component=GCS_COMPONENT_ID)

    upload_b = client(b)
    bus.add("gcs", upload_b, system=GCS_SYSTEM_ID, component=GCS_COMPONENT_ID)
    bus.send("gcs", upload_b.start(0.0))
    upload_a = client(a)
    bus.attach("gcs", upload_a)
    bus.drop = lambda src, msg: src == "gcs" and msg.get_type() == "MISSION_COUNT"
    bus.send("gcs", upload_a.start(bus.now_s))
    bus.run(until_s=bus.now_s + 10.0, stop=lambda: upload_a.done)
    assert same_rows(server.stored(0), old) or same_rows(server.stored(0), a)


def test_an_idle_rate_limited_link_sends_at_once_taking_8_bits_a_byte() -> None:
    """72 bytes at 57,600 bit/s on an idle link: sent 10 ms after they were handed over."""
    assert sent_by_s(5.0, 0.0, 72, 57_600.0) == pytest.approx(5.01)


def test_a_busy_rate_limited_link_queues_the_datagram() -> None:
    """Busy until 5.02 s: a datagram handed over at 5.0 s starts then, done 10 ms later."""
    assert sent_by_s(5.0, 5.02, 72, 57_600.0) == pytest.approx(5.03)


def test_a_negative_rate_is_refused() -> None:
    """rate_bps below 0 is refused, naming the field."""
    with pytest.raises(ValueError, match="rate_bps"):
        Impairment(rate_bps=-1.0)
