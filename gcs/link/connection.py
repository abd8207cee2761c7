"""The GCS's pymavlink connections: the shared one, feeding a Dispatcher.

``udpin:0.0.0.0:14550`` listens and answers its peers (several vehicles on one port): on a signed
link the senders of correctly signed frames, on an unsigned one the senders of frames from an
autopilot (component 1), an onboard agent (191) or a ground station (190), each forgotten after 10 s
of silence (``missions/mavlink/peers.py``); ``udpout:HOST:PORT`` and ``tcp:HOST:PORT`` connect out;
``DEVICE,BAUD`` is a serial port (``/dev/ttyUSB0,57600``, a telemetry radio). URL check, open,
dialect, signing and read loop live in ``missions/mavlink/connection.py`` (shared with the onboard
agent).
"""

from __future__ import annotations

from gcs.link.dispatch import Dispatcher
from missions.mavlink.identity import AGENT_COMPONENT_ID, QGC_COMPONENT_ID
from missions.mavlink.peers import ANY, PeerPolicy
from missions.mavlink.connection import (SCHEMES as SCHEMES, MavConnection,
                                         check_url as check_url, split_urls as split_urls)
from missions.mavlink.signing import SigningKey

AUTOPILOT_COMPONENT_ID = 1
# Whom an unsigned listening link answers: every vehicle's autopilot and onboard agent, and
# operators' ground stations (QGroundControl, Mission Planner), which get our STATUSTEXT.
DEFAULT_PEERS = PeerPolicy.of(identities=((ANY, AUTOPILOT_COMPONENT_ID),
                                          (ANY, AGENT_COMPONENT_ID), (ANY, QGC_COMPONENT_ID)))


class MavLink(MavConnection):
    """One pymavlink connection: ``send`` from the loop, ``run`` feeds a Dispatcher."""

    def __init__(self, url: str, *, dispatcher: Dispatcher, source_system: int,
                 source_component: int, signing_key: SigningKey | None = None,
                 link_id: int = 1, signing_policy: str = "require_signed",
                 peer_policy: PeerPolicy = DEFAULT_PEERS) -> None:
        self.name = url
        self._dispatcher = dispatcher
        super().__init__(url, on_message=self._dispatch, source_system=source_system,
                         source_component=source_component, signing_key=signing_key,
                         link_id=link_id, signing_policy=signing_policy,
                         peer_policy=peer_policy)

    def _dispatch(self, msg: object) -> None:
        self._dispatcher.dispatch(msg, self.name)
