"""pymavlink connections by URL, bound to our dialect, read by the event loop.

``udpin:0.0.0.0:14550`` listens and answers every peer that has written to it (several vehicles
on one port); ``udpout:HOST:PORT`` and ``tcp:HOST:PORT`` connect out. MAVLINK20 is set before
pymavlink is imported so every link speaks MAVLink 2 (mission_type and our dialect need it).
"""

from __future__ import annotations

import asyncio
import logging
import os
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil  # noqa: E402

from gcs.link.dispatch import Dispatcher  # noqa: E402
from missions.mavlink.dialect import mavlink_for  # noqa: E402
from missions.mavlink.signing import SigningKey, secure_link  # noqa: E402

log = logging.getLogger(__name__)

SCHEMES = ("udpin:", "udpout:", "udp:", "tcp:", "tcpin:")
_POLL_S = 0.005  # only for transports without a stable socket to watch (tcp reconnects)
_MAX_PER_WAKEUP = 256  # yield to other tasks even under a flood


def check_url(url: str) -> str:
    """The URL if it names a transport we support; ValueError naming the value otherwise."""
    if not url.startswith(SCHEMES) or url.count(":") != 2:
        raise ValueError(f"connect URL {url!r}: expected one of {', '.join(SCHEMES)}HOST:PORT")
    port = url.rsplit(":", 1)[1]
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"connect URL {url!r}: port must be 1..65535")
    return url


class MavLink:
    """One pymavlink connection: ``send`` from the loop, ``run`` feeds a Dispatcher."""

    def __init__(self, url: str, *, dispatcher: Dispatcher, source_system: int,
                 source_component: int, signing_key: SigningKey | None = None,
                 link_id: int = 1, signing_policy: str = "require_signed") -> None:
        self.url = check_url(url)
        self.name = url
        self._dispatcher = dispatcher
        self.conn: Any = mavutil.mavlink_connection(
            url, source_system=source_system, source_component=source_component,
            autoreconnect=url.startswith("tcp:"),
        )
        self.mav = mavlink_for(self.conn, source_system=source_system,
                               source_component=source_component)
        # After mavlink_for (it replaces conn.mav); refused frames arrive as BAD_DATA.
        self.signed = signing_key is not None and secure_link(
            self.conn, signing_key, policy=signing_policy, link_id=link_id)
        self.received = 0
        self.sent = 0

    @property
    def local_port(self) -> int | None:
        """The bound UDP port (tests bind port 0 and ask which one they got)."""
        port = getattr(self.conn, "port", None)
        try:
            return int(port.getsockname()[1]) if port is not None else None
        except OSError:
            return None

    def send(self, msg: Any) -> None:
        self.mav.send(msg)
        self.sent += 1

    def _drain(self) -> None:
        for _ in range(_MAX_PER_WAKEUP):
            try:
                msg = self.conn.recv_msg()
            except (OSError, ConnectionError) as exc:
                log.warning("link %s: receive failed: %s", self.name, exc)
                return
            if msg is None:
                return
            if msg.get_type() == "BAD_DATA":
                continue
            self.received += 1
            self._dispatcher.dispatch(msg, self.name)

    async def run(self) -> None:
        """Read until cancelled: on socket readiness for UDP, by short polls otherwise."""
        loop = asyncio.get_running_loop()
        if isinstance(self.conn, mavutil.mavudp):
            fd = self.conn.port.fileno()
            loop.add_reader(fd, self._drain)
            try:
                await asyncio.Event().wait()
            finally:
                loop.remove_reader(fd)
        else:
            while True:
                self._drain()
                await asyncio.sleep(_POLL_S)

    def close(self) -> None:
        self.conn.close()
