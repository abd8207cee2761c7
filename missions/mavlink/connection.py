"""One pymavlink connection by URL, bound to our dialect, read by the event loop.

The part the GCS link (``gcs/link/connection.py``) and the onboard link
(``onboard/link/connection.py``) share: the URL check, the pymavlink open with our dialect and
optional signing, and the read loop (``add_reader`` on the UDP socket, short polls for transports
without a stable socket). Each side wraps it with its own message sink and send policy.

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
POLL_S = 0.005  # transports without a socket to watch (tcp reconnects)
MAX_PER_WAKEUP = 256  # let other tasks run even under a flood

MessageSink = Callable[[Any], None]


def check_url(url: str) -> str:
    """The URL if it names a transport we support; ValueError naming the value otherwise."""
    if not url.startswith(SCHEMES) or url.count(":") != 2:
        raise ValueError(f"connect URL {url!r}: expected one of {', '.join(SCHEMES)}HOST:PORT")
    port = url.rsplit(":", 1)[1]
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"connect URL {url!r}: port must be 1..65535")
    return url


class MavConnection:
    """``send`` from the loop; ``run`` hands every decoded message to ``on_message``.

    Frames the parser or the signing policy refused (BAD_DATA) are dropped before the sink and
    not counted in ``received``. ``send`` lets OSError through; a wrapper decides what it means.
    """

    def __init__(self, url: str, *, on_message: MessageSink, source_system: int,
                 source_component: int, signing_key: SigningKey | None = None,
                 link_id: int = 1, signing_policy: str = "require_signed") -> None:
        self.url = check_url(url)
        self._on_message = on_message
        self.conn: Any = mavutil.mavlink_connection(
            url, source_system=source_system, source_component=source_component,
            autoreconnect=url.startswith("tcp:"))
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
        except (OSError, AttributeError):
            return None

    def send(self, msg: Any) -> None:
        self.mav.send(msg)
        self.sent += 1

    def drain(self) -> int:
        """Hand on what is waiting, at most MAX_PER_WAKEUP messages; how many were handed on."""
        handed = 0
        for _ in range(MAX_PER_WAKEUP):
            try:
                msg = self.conn.recv_msg()
            except (OSError, ConnectionError) as exc:
                log.warning("event=receive_failed link=%s error=%s", self.url, exc)
                break
            if msg is None:
                break
            if msg.get_type() == "BAD_DATA":
                continue
            self.received += 1
            handed += 1
            self._on_message(msg)
        return handed

    async def run(self) -> None:
        """Read until cancelled: on socket readiness for UDP, by short polls otherwise."""
        loop = asyncio.get_running_loop()
        if isinstance(self.conn, mavutil.mavudp):
            fd = self.conn.port.fileno()
            loop.add_reader(fd, self.drain)
            try:
                await asyncio.Event().wait()
            finally:
                loop.remove_reader(fd)
        else:
            while True:
                self.drain()
                await asyncio.sleep(POLL_S)

    def close(self) -> None:
        self.conn.close()
