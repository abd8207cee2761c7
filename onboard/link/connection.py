"""The onboard agent's pymavlink connection: the shared one, with the agent's handler and send.

URL check, open, dialect, signing and read loop live in ``missions/mavlink/connection.py``
(shared with the GCS). Here: the handler gets each message with this connection, one failing
handler never stops the read loop, and a send that fails at the socket is logged, not raised
(the agent keeps serving; its timeouts notice what never arrived).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

from missions.mavlink.connection import SCHEMES as SCHEMES, MavConnection, check_url as check_url
from missions.mavlink.peers import PeerPolicy
from missions.mavlink.signing import SigningKey

log = logging.getLogger(__name__)

Handler = Callable[[Any, "Connection"], None]


class LinkError(RuntimeError):
    """A link operation that did not complete (no vehicle, no ACK, a failed transfer)."""


class Connection(MavConnection):
    """``send`` from the loop; ``run`` hands every message to ``handler`` until cancelled."""

    def __init__(self, url: str, *, handler: Handler, source_system: int,
                 source_component: int, signing_key: SigningKey | None = None,
                 link_id: int = 20, peer_policy: PeerPolicy | None = None) -> None:
        self._handler = handler
        super().__init__(url, on_message=self._handle, source_system=source_system,
                         source_component=source_component, signing_key=signing_key,
                         link_id=link_id, signing_policy="require_signed",
                         peer_policy=peer_policy)

    def _handle(self, msg: Any) -> None:
        try:
            self._handler(msg, self)
        except Exception:
            # A bug in one consumer must not stop telemetry for every other one.
            log.exception("event=handler_failed link=%s type=%s", self.url, msg.get_type())

    def send(self, msg: Any) -> None:
        try:
            super().send(msg)
        except OSError as exc:
            log.warning("event=send_failed link=%s type=%s error=%s", self.url, msg.get_type(), exc)
