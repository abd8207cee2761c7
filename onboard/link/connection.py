"""One pymavlink connection by URL, bound to our dialect, read by the event loop.

MAVLINK20 is set before pymavlink is imported: mission_type and our dialect need MAVLink 2.
``udpin:`` listens and answers whoever wrote to it (it cannot send before the first packet);
``udpout:``/``tcp:`` connect out.
"""

from __future__ import annotations

import asyncio
import logging
import os
from collections.abc import Callable
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil  # noqa: E402

from missions.mavlink.dialect import mavlink_for  # noqa: E402
from missions.mavlink.signing import SigningKey, secure_link  # noqa: E402

log = logging.getLogger(__name__)

SCHEMES = ("udpin:", "udpout:", "udp:", "tcp:", "tcpin:")
_POLL_S = 0.005  # transports without a socket to watch (tcp reconnects)
_MAX_PER_WAKEUP = 256  # let other tasks run even under a flood

Handler = Callable[[Any, "Connection"], None]


class LinkError(RuntimeError):
    """A link operation that did not complete (no vehicle, no ACK, a failed transfer)."""


def check_url(url: str) -> str:
    """The URL if it names a transport we support; ValueError naming the value otherwise."""
    if not url.startswith(SCHEMES) or url.count(":") != 2:
        raise ValueError(f"connect URL {url!r}: expected one of {', '.join(SCHEMES)}HOST:PORT")
    port = url.rsplit(":", 1)[1]
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"connect URL {url!r}: port must be 1..65535")
    return url


class Connection:
    """``send`` from the loop; ``run`` hands every message to ``handler`` until cancelled."""

    def __init__(self, url: str, *, handler: Handler, source_system: int,
                 source_component: int, signing_key: SigningKey | None = None,
                 link_id: int = 20) -> None:
        self.url = check_url(url)
        self._handler = handler
        self.conn: Any = mavutil.mavlink_connection(
            url, source_system=source_system, source_component=source_component,
            autoreconnect=url.startswith("tcp:"))
        self.mav = mavlink_for(self.conn, source_system=source_system,
                               source_component=source_component)
        # After mavlink_for (it replaces conn.mav); refused frames arrive as BAD_DATA.
        self.signed = signing_key is not None and secure_link(
            self.conn, signing_key, policy="require_signed", link_id=link_id)
        self.received = 0
        self.sent = 0

    @property
    def local_port(self) -> int | None:
        port = getattr(self.conn, "port", None)
        try:
            return int(port.getsockname()[1]) if port is not None else None
        except (OSError, AttributeError):
            return None

    def send(self, msg: Any) -> None:
        try:
            self.mav.send(msg)
        except OSError as exc:
            log.warning("event=send_failed link=%s type=%s error=%s", self.url, msg.get_type(), exc)
            return
        self.sent += 1

    def _drain(self) -> None:
        for _ in range(_MAX_PER_WAKEUP):
            try:
                msg = self.conn.recv_msg()
            except (OSError, ConnectionError) as exc:
                log.warning("event=receive_failed link=%s error=%s", self.url, exc)
                return
            if msg is None:
                return
            if msg.get_type() == "BAD_DATA":
                continue
            self.received += 1
            try:
                self._handler(msg, self)
            except Exception:
                # A bug in one consumer must not stop telemetry for every other one.
                log.exception("event=handler_failed link=%s type=%s", self.url, msg.get_type())

    async def run(self) -> None:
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
