"""UDP links on 127.0.0.1 (asyncio datagrams) and the parser each one feeds.

A link is ``udpout:HOST:PORT`` (send there from an ephemeral port, as PX4 SITL does towards
14550/14540) or ``udpin:HOST:PORT`` (bind there). A ``udpout`` link always sends to its destination;
either kind also answers the peers it learns (``missions/mavlink/peers.py``): the senders of a
correctly signed frame on a signed link, or of a frame from a ground station (component 195 or 190)
or an onboard agent (191) on an unsigned one, each forgotten after 10 s of silence. A sender of
garbage, of unsigned or wrongly signed frames on a signed link, or of frames from other identities
on an unsigned one, is never answered. Datagrams carry whole MAVLink frames, so the parser is reset
before each one: a garbage datagram can then never swallow the start of the next good frame.
"""

from __future__ import annotations

import asyncio
import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

from missions.mavlink import uav_replan_dialect as mavlink  # noqa: E402
from missions.mavlink.identity import (  # noqa: E402
    AGENT_COMPONENT_ID, GCS_COMPONENT_ID, QGC_COMPONENT_ID,
)
from missions.mavlink.peers import ANY, PeerPolicy, PeerTable  # noqa: E402
from missions.mavlink.ports import PortInUseError, is_addr_in_use  # noqa: E402
from missions.mavlink.signing import LinkPolicy  # noqa: E402

log = logging.getLogger(__name__)
INBOX_LIMIT = 20000
Address = tuple[str, int]
# Whom an unsigned link answers besides its destination: ground stations (ours, QGroundControl,
# MAVSDK) and onboard agents.
UNSIGNED_PEERS = PeerPolicy.of(identities=((ANY, GCS_COMPONENT_ID), (ANY, QGC_COMPONENT_ID),
                                           (ANY, AGENT_COMPONENT_ID)))


@dataclass(frozen=True, slots=True, kw_only=True)
class LinkSpec:
    name: str
    mode: str  # "udpout" or "udpin"
    host: str
    port: int
    # What this link accepts once a signing key is configured (missions.mavlink.signing):
    # require_signed (the default, GCS and companion links), require_signed:NAME,..., or
    # accept_unsigned (a link marked for MAVSDK, which cannot sign).
    policy: str = "require_signed"

    @classmethod
    def parse(cls, url: str, *, name: str) -> LinkSpec:
        """``udpout:127.0.0.1:14550``, ``udpin:0.0.0.0:14560`` (``udpout://...`` too), with an
        optional ``,policy=require_signed|accept_unsigned`` suffix."""
        policy = "require_signed"
        if "," in url:
            url, _, option = url.partition(",")
            key, _, value = option.partition("=")
            if key.strip() != "policy" or not value.strip():
                raise ValueError(f"link option {option!r}: expected policy=require_signed or "
                                 "policy=accept_unsigned")
            policy = value.strip()
            try:
                LinkPolicy.parse(policy)
            except ValueError as exc:
                raise ValueError(f"link {url!r}: {exc}") from None
        text = url.replace("://", ":")
        parts = text.split(":")
        if len(parts) != 3 or parts[0] not in ("udpout", "udpin"):
            raise ValueError(f"link {url!r}: expected udpout:HOST:PORT or udpin:HOST:PORT")
        mode, host, port_text = parts
        try:
            port = int(port_text)
        except ValueError:
            raise ValueError(f"link {url!r}: port {port_text!r} is not a number") from None
        if not 0 <= port <= 65535 or (mode == "udpout" and port == 0):
            raise ValueError(f"link {url!r}: port out of range")
        return cls(name=name, mode=mode, host=host or "127.0.0.1", port=port, policy=policy)

    @property
    def url(self) -> str:
        return f"{self.mode}:{self.host}:{self.port}"


def new_parser() -> mavlink.MAVLink:
    parser = mavlink.MAVLink(None, 0, 0)
    parser.robust_parsing = True
    return parser


def parse_datagram(parser: mavlink.MAVLink, data: bytes) -> list[Any]:
    """The good messages in one datagram; bad bytes are dropped, never raised."""
    parser.buf = bytearray()
    parser.buf_index = 0
    parser.expected_length = mavlink.HEADER_LEN_V1 + 2
    parser.have_prefix_error = False
    try:
        msgs = parser.parse_buffer(data) or []
    except Exception:  # pymavlink raises a zoo of types on hostile bytes; a vehicle must not die
        log.debug("undecodable datagram of %d bytes", len(data), exc_info=True)
        return []
    return [m for m in msgs if m.get_type() != "BAD_DATA"]


class UdpLink(asyncio.DatagramProtocol):
    """One UDP link: ``inbox`` of (datagram, sender); ``heard`` once a frame of it was accepted,
    which is what makes a sender a peer; ``send`` to the destination and the peers."""

    def __init__(self, spec: LinkSpec, *, peer_policy: PeerPolicy = UNSIGNED_PEERS,
                 peer_clock: Callable[[], float] = time.monotonic) -> None:
        self.spec = spec
        self.inbox: asyncio.Queue[tuple[bytes, Address]] = asyncio.Queue(INBOX_LIMIT)
        # ``signed`` is set by the endpoint once it knows whether this link checks signatures.
        self.peers = PeerTable(peer_policy, signed=False, label=f"{spec.name} {spec.url}",
                               clock=peer_clock)
        self.dropped = 0
        self.sent = 0
        self._transport: asyncio.DatagramTransport | None = None
        self._default: Address | None = (spec.host, spec.port) if spec.mode == "udpout" else None

    async def open(self) -> UdpLink:
        loop = asyncio.get_running_loop()
        if self.spec.mode == "udpout":
            await loop.create_datagram_endpoint(lambda: self, local_addr=("127.0.0.1", 0))
            return self
        # asyncio binds without SO_REUSEADDR, so the kernel refuses a port another socket holds
        # (pymavlink's udpin included); say which port instead of a traceback.
        try:
            await loop.create_datagram_endpoint(lambda: self,
                                                local_addr=(self.spec.host, self.spec.port))
        except OSError as exc:
            if is_addr_in_use(exc):
                raise PortInUseError(url=self.spec.url, transport="UDP", host=self.spec.host,
                                     port=self.spec.port) from None
            raise
        return self

    @property
    def local_address(self) -> Address:
        assert self._transport is not None
        host, port = self._transport.get_extra_info("sockname")[:2]
        return str(host), int(port)

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self._transport = transport  # type: ignore[assignment]

    def datagram_received(self, data: bytes, addr: Address) -> None:
        try:
            self.inbox.put_nowait((data, addr))
        except asyncio.QueueFull:
            self.dropped += 1

    def heard(self, address: Address, msg: Any) -> bool:
        """A frame from ``address`` passed the parser and the signing check; True if its sender
        is now a peer (answered until silent for 10 s)."""
        return self.peers.heard(address, msg)

    def error_received(self, exc: Exception) -> None:
        # Nobody listening on a default destination yet (ICMP port unreachable): normal.
        log.debug("link %s: %s", self.spec.name, exc)

    def send(self, buf: bytes) -> None:
        if self._transport is None or self._transport.is_closing():
            return
        targets = self.peers.targets()
        if self._default is not None and self._default not in targets:
            targets.append(self._default)
        for addr in targets:
            self._transport.sendto(buf, addr)
            self.sent += 1

    def close(self) -> None:
        if self._transport is not None:
            self._transport.close()
