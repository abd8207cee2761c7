"""Listening ports that are ours alone: a port another process holds is an error, not a share.

pymavlink's ``udpin`` sets SO_REUSEADDR before it binds. On Linux two UDP sockets that both set
it may bind the same address and port, and the kernel then delivers each datagram to only one of
them: a second ``gcs serve`` (or MAVProxy, or QGroundControl) on 14550 starts without a word and
quietly takes part of the vehicle's traffic. So before a listening link binds, ``claim`` binds
the port once with a plain socket (neither SO_REUSEADDR nor SO_REUSEPORT), which fails whoever
holds it and however they bound it; and once the link is bound, ``make_exclusive`` clears
SO_REUSEADDR on its socket so that a later binder fails too (Linux checks the flag on both
sockets). What is left is the moment between the probe and pymavlink's own bind, in which a
third process that sets SO_REUSEADDR could still slip in.

Only the standard library: the simulator's asyncio links use this as well as the pymavlink ones.
"""

from __future__ import annotations

import errno
import socket
from dataclasses import dataclass
from typing import Literal

Transport = Literal["UDP", "TCP"]
# URL schemes that bind a local port (pymavlink's "udp:" listens, like "udpin:").
LISTENING_SCHEMES: dict[str, Transport] = {"udpin": "UDP", "udp": "UDP", "tcpin": "TCP"}


class PortInUseError(OSError):
    """A listening link's port is held by another socket (another process, usually)."""

    def __init__(self, *, url: str, transport: Transport, host: str, port: int) -> None:
        super().__init__(errno.EADDRINUSE,
                         f"{transport} port {port} on {host} ({url}) is already in use by "
                         f"another process; stop it or choose another port")
        self.url = url
        self.transport = transport
        self.host = host
        self.port = port

    def __str__(self) -> str:
        return str(self.strerror)


@dataclass(frozen=True, slots=True, kw_only=True)
class ListenAddress:
    url: str
    transport: Transport
    host: str
    port: int

    def in_use(self) -> PortInUseError:
        return PortInUseError(url=self.url, transport=self.transport, host=self.host,
                              port=self.port)


def listen_address(url: str) -> ListenAddress | None:
    """Where a ``SCHEME:HOST:PORT`` URL binds, None for one that connects out (or a serial
    device). Port 0 asks the kernel for a free port and needs no claim, so it gives None too."""
    scheme, _, rest = url.partition(":")
    transport = LISTENING_SCHEMES.get(scheme)
    host, _, port = rest.rpartition(":")
    if transport is None or not port.isdigit() or int(port) == 0:
        return None
    return ListenAddress(url=url, transport=transport, host=host, port=int(port))


def claim(address: ListenAddress) -> None:
    """PortInUseError if anything is bound to the address now; the probe is closed again."""
    kind = socket.SOCK_DGRAM if address.transport == "UDP" else socket.SOCK_STREAM
    with socket.socket(socket.AF_INET, kind) as probe:
        try:
            probe.bind((address.host, address.port))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise address.in_use() from None
            raise


def make_exclusive(sock: socket.socket) -> None:
    """Clear SO_REUSEADDR on a bound socket, so no later socket can share its port."""
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 0)


def is_addr_in_use(exc: OSError) -> bool:
    return exc.errno == errno.EADDRINUSE
