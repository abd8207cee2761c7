"""The GCS's pymavlink connections: the shared one, feeding a Dispatcher.

``udpin:0.0.0.0:14550`` listens and answers every peer that has written to it (several vehicles
on one port); ``udpout:HOST:PORT`` and ``tcp:HOST:PORT`` connect out; ``DEVICE,BAUD`` is a serial
port (``/dev/ttyUSB0,57600``, a telemetry radio). URL check, open, dialect, signing and read loop
live in ``missions/mavlink/connection.py`` (shared with the onboard agent).
"""

from __future__ import annotations

from gcs.link.dispatch import Dispatcher
from missions.mavlink.connection import (SCHEMES as SCHEMES, MavConnection,
                                         check_url as check_url, split_urls as split_urls)
from missions.mavlink.signing import SigningKey


class MavLink(MavConnection):
    """One pymavlink connection: ``send`` from the loop, ``run`` feeds a Dispatcher."""

    def __init__(self, url: str, *, dispatcher: Dispatcher, source_system: int,
                 source_component: int, signing_key: SigningKey | None = None,
                 link_id: int = 1, signing_policy: str = "require_signed") -> None:
        self.name = url
        self._dispatcher = dispatcher
        super().__init__(url, on_message=self._dispatch, source_system=source_system,
                         source_component=source_component, signing_key=signing_key,
                         link_id=link_id, signing_policy=signing_policy)

    def _dispatch(self, msg: object) -> None:
        self._dispatcher.dispatch(msg, self.name)
