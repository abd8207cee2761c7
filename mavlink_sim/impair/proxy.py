"""A UDP impairment proxy on loopback: drop, duplicate, reorder, delay and corrupt datagrams.

Sits between a client and a target endpoint (``client -> listen -> target`` and back). Each
client address that writes to the listen port gets its own upstream socket towards the target,
so the target sees one peer per client (as through a NAT) and replies find their way back.
Each direction has its own ``Impairment`` and its own seeded ``random.Random`` per client: the
k-th datagram of a direction meets the same fate for the same seed, whatever the timing.

    async with ImpairmentProxy(target=("127.0.0.1", vehicle_port),
                               to_target=Impairment(drop_p=0.3),
                               to_client=Impairment(drop_p=0.3), seed=7) as proxy:
        client = mavlink_connection(f"udpout:127.0.0.1:{proxy.port}")

A corrupted datagram has one byte XOR-ed with a random non-zero value; the MAVLink CRC (or the
signature, for a byte in the trailer) then rejects it. Started only on 127.0.0.1 addresses.
"""

from __future__ import annotations

import asyncio
import ipaddress
import logging
import math
import random
import socket
from dataclasses import dataclass, fields
from types import TracebackType

log = logging.getLogger(__name__)

Address = tuple[str, int]
_MAX_DATAGRAM = 65535
_MAX_PER_WAKEUP = 256  # let other tasks run under a flood


@dataclass(frozen=True, slots=True, kw_only=True)
class Impairment:
    """What happens to datagrams in one direction. Probabilities are per datagram, 0..1.

    ``reorder_p``: hold a datagram and release it right after the next one (or after
    ``reorder_hold_max_ms`` if none comes). Delay is ``delay_ms`` plus uniform 0..``jitter_ms``
    per copy, so jitter alone can also reorder. ``rate_bps`` (0: unlimited) makes the direction a
    link of that many bits per second: datagrams queue and each takes 8 bits per byte to send
    before its delay starts, as on a telemetry radio.
    """

    drop_p: float = 0.0
    duplicate_p: float = 0.0
    reorder_p: float = 0.0
    corrupt_p: float = 0.0
    delay_ms: float = 0.0
    jitter_ms: float = 0.0
    reorder_hold_max_ms: float = 50.0
    rate_bps: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not math.isfinite(value):
                raise ValueError(f"Impairment.{f.name}: must be finite (got {value!r})")
            if f.name.endswith("_p") and not 0.0 <= value <= 1.0:
                raise ValueError(f"Impairment.{f.name}: must be in 0..1 (got {value!r})")
            if f.name.endswith("_ms") and not 0.0 <= value <= 10_000.0:
                raise ValueError(f"Impairment.{f.name}: must be in 0..10000 ms (got {value!r})")
            if f.name.endswith("_bps") and value < 0.0:
                raise ValueError(f"Impairment.{f.name}: must be >= 0 (got {value!r})")


@dataclass(frozen=True, slots=True, kw_only=True)
class DirectionCounters:
    """Datagrams in one direction: ``forwarded`` counts copies sent (duplicates included)."""

    received: int = 0
    forwarded: int = 0
    dropped: int = 0
    duplicated: int = 0
    reordered: int = 0
    corrupted: int = 0
    delayed: int = 0
    send_errors: int = 0

    def __add__(self, other: DirectionCounters) -> DirectionCounters:
        return DirectionCounters(**{f.name: getattr(self, f.name) + getattr(other, f.name)
                                    for f in fields(self)})

    def as_dict(self) -> dict[str, int]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True, slots=True, kw_only=True)
class ProxyCounters:
    to_target: DirectionCounters
    to_client: DirectionCounters
    clients: int
    refused_clients: int


Emission = tuple[float, bytes]  # (delay s, datagram)


class Impairer:
    """The pure part: decides each datagram's fate. No sockets, no clock."""

    def __init__(self, impairment: Impairment, rng: random.Random) -> None:
        self.impairment = impairment
        self._rng = rng
        self._held: bytes | None = None
        self._n = {f.name: 0 for f in fields(DirectionCounters)}

    @property
    def holding(self) -> bool:
        return self._held is not None

    def counters(self) -> DirectionCounters:
        return DirectionCounters(**self._n)

    def count_send_error(self) -> None:
        self._n["send_errors"] += 1

    def process(self, datagram: bytes) -> list[Emission]:
        """The datagrams to send now (each after its delay) for one received datagram."""
        imp, rng = self.impairment, self._rng
        # Every draw is made for every datagram, so one decision never shifts the next ones.
        u_drop, u_dup, u_reorder, u_corrupt = rng.random(), rng.random(), rng.random(), rng.random()
        where, flip = rng.random(), rng.randrange(1, 256)
        jitters = (rng.random(), rng.random())
        self._n["received"] += 1
        if u_drop < imp.drop_p:
            self._n["dropped"] += 1
            return []
        if u_corrupt < imp.corrupt_p and datagram:
            data = bytearray(datagram)
            data[min(int(where * len(data)), len(data) - 1)] ^= flip
            datagram = bytes(data)
            self._n["corrupted"] += 1
        copies = 2 if u_dup < imp.duplicate_p else 1
        self._n["duplicated"] += copies - 1
        out = [(self._delay_s(j), datagram) for j in jitters[:copies]]
        if self._held is None and u_reorder < imp.reorder_p:
            self._held = datagram
            self._n["reordered"] += 1
            out = out[1:]  # a duplicate still goes now; the original after the next datagram
        else:
            out += self._take_held(after_s=max((d for d, _ in out), default=0.0))
        return self._count_out(out)

    def release(self) -> list[Emission]:
        """The held datagram, when its hold time ran out with no datagram after it."""
        return self._count_out(self._take_held())

    def _count_out(self, out: list[Emission]) -> list[Emission]:
        self._n["forwarded"] += len(out)
        self._n["delayed"] += sum(1 for delay_s, _ in out if delay_s > 0.0)
        return out

    def _take_held(self, *, after_s: float = 0.0) -> list[Emission]:
        if self._held is None:
            return []
        held, self._held = self._held, None
        # Just after the datagram that overtook it, even when that one drew more jitter; timers
        # due at the same instant have no guaranteed order, hence the 0.1 ms.
        delay_s = max(self._delay_s(0.0), after_s + 1e-4 if after_s > 0.0 else 0.0)
        return [(delay_s, held)]

    def _delay_s(self, u_jitter: float) -> float:
        imp = self.impairment
        return (imp.delay_ms + u_jitter * imp.jitter_ms) / 1000.0


def sent_by_s(now_s: float, busy_until_s: float, n_bytes: int, rate_bps: float) -> float:
    """When a datagram of ``n_bytes`` handed over at ``now_s`` has been sent on a link of
    ``rate_bps`` that is busy until ``busy_until_s``: it waits its turn, then 8 bits a byte."""
    return max(now_s, busy_until_s) + 8.0 * n_bytes / rate_bps


def _loopback(address: Address, what: str) -> Address:
    host, port = address
    host = "127.0.0.1" if host == "localhost" else host
    try:
        ok = ipaddress.ip_address(host).is_loopback
    except ValueError:
        ok = False
    if not ok or not 0 <= int(port) < 65536:
        raise ValueError(f"ImpairmentProxy {what} {address!r}: must be a loopback address")
    return host, int(port)


class _Client:
    def __init__(self, address: Address, upstream: socket.socket, up: Impairer,
                 down: Impairer) -> None:
        self.address = address
        self.upstream = upstream
        self.up = up  # client -> target
        self.down = down  # target -> client
        self.timers: dict[str, asyncio.TimerHandle | None] = {"up": None, "down": None}
        self.busy_until: dict[str, float] = {"up": 0.0, "down": 0.0}  # rate-limited sending


class ImpairmentProxy:
    """The proxy: one listen socket for clients, one upstream socket per client.

    ``start()``/``close()`` or ``async with``; ``port`` is the listen port clients write to.
    At most ``max_clients`` client addresses are served; datagrams from more are dropped.
    """

    def __init__(self, *, target: Address, to_target: Impairment | None = None,
                 to_client: Impairment | None = None, seed: int = 0,
                 listen: Address = ("127.0.0.1", 0), max_clients: int = 32) -> None:
        self.target = _loopback(target, "target")
        self.listen = _loopback(listen, "listen")
        self.to_target = Impairment() if to_target is None else to_target
        self.to_client = Impairment() if to_client is None else to_client
        self.seed = seed
        self.max_clients = max_clients
        self._sock: socket.socket | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._clients: dict[Address, _Client] = {}
        self._pending: set[asyncio.TimerHandle] = set()
        self._refused = 0

    @property
    def port(self) -> int:
        if self._sock is None:
            raise RuntimeError("ImpairmentProxy: not started")
        return int(self._sock.getsockname()[1])

    @property
    def address(self) -> Address:
        return (self.listen[0], self.port)

    async def start(self) -> ImpairmentProxy:
        self._loop = asyncio.get_running_loop()
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.setblocking(False)
        sock.bind(self.listen)
        self._sock = sock
        self._loop.add_reader(sock.fileno(), self._from_clients)
        log.info("impairment proxy %s:%d -> %s:%d (to target %s, to client %s, seed %d)",
                 *self.address, *self.target, self.to_target, self.to_client, self.seed)
        return self

    async def close(self) -> None:
        for handle in self._pending:
            handle.cancel()
        self._pending.clear()
        for client in self._clients.values():
            for timer in client.timers.values():
                if timer is not None:
                    timer.cancel()
            self._unwatch(client.upstream)
        self._clients.clear()
        if self._sock is not None:
            self._unwatch(self._sock)
            self._sock = None

    async def __aenter__(self) -> ImpairmentProxy:
        return await self.start()

    async def __aexit__(self, exc_type: type[BaseException] | None,
                        exc: BaseException | None, tb: TracebackType | None) -> None:
        await self.close()

    def counters(self) -> ProxyCounters:
        up, down = DirectionCounters(), DirectionCounters()
        for client in self._clients.values():
            up, down = up + client.up.counters(), down + client.down.counters()
        return ProxyCounters(to_target=up, to_client=down, clients=len(self._clients),
                             refused_clients=self._refused)

    # --- sockets ----------------------------------------------------------------------------
    def _unwatch(self, sock: socket.socket) -> None:
        if self._loop is not None:
            self._loop.remove_reader(sock.fileno())
        sock.close()

    def _client_for(self, address: Address) -> _Client | None:
        client = self._clients.get(address)
        if client is not None or self._loop is None:
            return client
        if len(self._clients) >= self.max_clients:
            self._refused += 1
            return None
        index = len(self._clients)
        upstream = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        upstream.setblocking(False)
        upstream.bind((self.listen[0], 0))
        upstream.connect(self.target)
        client = _Client(
            address, upstream,
            up=Impairer(self.to_target, random.Random(f"{self.seed}/{index}/to_target")),
            down=Impairer(self.to_client, random.Random(f"{self.seed}/{index}/to_client")),
        )
        self._clients[address] = client
        self._loop.add_reader(upstream.fileno(), self._from_target, client)
        log.info("impairment proxy: client %s:%d via upstream port %d", *address,
                 upstream.getsockname()[1])
        return client

    def _from_clients(self) -> None:
        assert self._sock is not None
        for _ in range(_MAX_PER_WAKEUP):
            try:
                data, address = self._sock.recvfrom(_MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError as exc:  # ICMP errors surface here on some kernels
                log.debug("impairment proxy: listen socket: %s", exc)
                continue
            client = self._client_for((address[0], int(address[1])))
            if client is not None:
                self._impair(client, "up", data)

    def _from_target(self, client: _Client) -> None:
        for _ in range(_MAX_PER_WAKEUP):
            try:
                data = client.upstream.recv(_MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError as exc:  # ConnectionRefused: the target is not listening (yet)
                log.debug("impairment proxy: upstream for %s: %s", client.address, exc)
                continue
            self._impair(client, "down", data)

    def _impair(self, client: _Client, direction: str, data: bytes) -> None:
        impairer = client.up if direction == "up" else client.down
        self._emit(client, direction, impairer.process(data))
        timer = client.timers[direction]
        if timer is not None and not impairer.holding:
            timer.cancel()
            client.timers[direction] = None
        if impairer.holding and client.timers[direction] is None:
            assert self._loop is not None
            client.timers[direction] = self._loop.call_later(
                impairer.impairment.reorder_hold_max_ms / 1000.0, self._release, client,
                direction)

    def _release(self, client: _Client, direction: str) -> None:
        client.timers[direction] = None
        impairer = client.up if direction == "up" else client.down
        self._emit(client, direction, impairer.release())

    def _emit(self, client: _Client, direction: str, emissions: list[Emission]) -> None:
        assert self._loop is not None
        impairment = self.to_target if direction == "up" else self.to_client
        for delay_s, data in emissions:
            if impairment.rate_bps > 0.0:
                now_s = self._loop.time()
                client.busy_until[direction] = sent_by_s(now_s, client.busy_until[direction],
                                                         len(data), impairment.rate_bps)
                delay_s += client.busy_until[direction] - now_s
            if delay_s <= 0.0:
                self._send(client, direction, data)
                continue
            handle: asyncio.TimerHandle | None = None

            def fire(data: bytes = data) -> None:
                self._pending.discard(handle)  # type: ignore[arg-type]
                self._send(client, direction, data)

            handle = self._loop.call_later(delay_s, fire)
            self._pending.add(handle)

    def _send(self, client: _Client, direction: str, data: bytes) -> None:
        try:
            if direction == "up":
                client.upstream.send(data)
            elif self._sock is not None:
                self._sock.sendto(data, client.address)
        except OSError as exc:  # buffer full, or nobody listening: the datagram is lost
            (client.up if direction == "up" else client.down).count_send_error()
            log.debug("impairment proxy: send %s failed: %s", direction, exc)

