"""Several links, one GCS: each component is answered on the link it was last heard on.

A vehicle's autopilot and its companion agent share a system id but often reach the GCS over
different links (the autopilot over its telemetry port, the agent over its own UDP link, since
stock firmware does not forward our dialect): a message addressed to a component goes where that
component last sent one of our dialect's messages (a link that carried them in carries them back:
an autopilot forwards the agent's HEARTBEAT to its GCS port but drops REPLAN_*), else where the
component was heard, and only otherwise where its system was.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Iterable, Sequence
from typing import Any

from gcs.link.connection import MavLink
from gcs.link.dispatch import ANY, Dispatcher
from missions.mavlink.dialect import is_dialect_message
from missions.mavlink.driver import Machine, drive

log = logging.getLogger(__name__)

AUTOPILOT_COMPONENT_ID = 1  # MAV_COMP_ID_AUTOPILOT1


class Router:
    def __init__(self, links: Sequence[MavLink], dispatcher: Dispatcher) -> None:
        if not links:
            raise ValueError("Router needs at least one link")
        self.links = tuple(links)
        self.dispatcher = dispatcher
        self._by_name = {link.name: link for link in self.links}
        self._link_of: dict[int, MavLink] = {}
        self._link_of_component: dict[tuple[int, int], MavLink] = {}
        self._dialect_link_of: dict[tuple[int, int], MavLink] = {}
        dispatcher.subscribe(ANY, self._learn)
        # One transfer at a time per vehicle: the vehicle serves one upload at a time, and two
        # machines reading the same replies would confuse each other.
        self._locks: dict[int, asyncio.Lock] = {}

    def _learn(self, msg: Any, link_name: str) -> None:
        link = self._by_name.get(link_name)
        if link is not None:
            self._link_of[msg.get_srcSystem()] = link
            source = (msg.get_srcSystem(), msg.get_srcComponent())
            self._link_of_component[source] = link
            if is_dialect_message(msg):
                self._dialect_link_of[source] = link

    def link_of(self, system_id: int) -> MavLink | None:
        return self._link_of.get(system_id)

    def send_to(self, system_id: int, msg: Any) -> None:
        """Send where the addressed component was heard, else where ``system_id`` was; on every
        link if it never was."""
        link = self._link_for(system_id, getattr(msg, "target_component", None),
                              dialect=is_dialect_message(msg))
        for each in (link,) if link is not None else self.links:
            each.send(msg)

    def send_to_autopilot(self, system_id: int, msg: Any) -> None:
        """Send where the vehicle's autopilot (component 1) was heard, else as ``send_to``: for
        what the ground stations beside the autopilot should see (STATUSTEXT for the operator),
        which a reply to the agent on its own link would not reach."""
        link = self._link_of_component.get((system_id, AUTOPILOT_COMPONENT_ID))
        if link is None:
            self.send_to(system_id, msg)
        else:
            link.send(msg)

    def _link_for(self, system_id: int, component: int | None, *, dialect: bool
                  ) -> MavLink | None:
        key = (system_id, component)
        if component and dialect and key in self._dialect_link_of:
            return self._dialect_link_of[key]
        if component and key in self._link_of_component:
            return self._link_of_component[key]
        return self._link_of.get(system_id)

    async def drive(self, machine: Machine, *, system_id: int,
                    message_types: Iterable[str]) -> None:
        """Run a protocol machine with vehicle ``system_id`` (``missions.mavlink.driver``): that
        system's messages of ``message_types`` in, the machine's answers sent to it."""
        inbox: asyncio.Queue[Any] = asyncio.Queue()

        def take(msg: Any, _link: str) -> None:
            if msg.get_srcSystem() == system_id:
                inbox.put_nowait(msg)

        with self.dispatcher.subscribed(message_types, take):
            await drive(machine, inbox=inbox, send=lambda m: self.send_to(system_id, m))

    def broadcast(self, msg: Any) -> None:
        for link in self.links:
            link.send(msg)

    def lock_for(self, system_id: int) -> asyncio.Lock:
        return self._locks.setdefault(system_id, asyncio.Lock())

    def close(self) -> None:
        for link in self.links:
            link.close()
