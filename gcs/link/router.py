"""Several links, one GCS: each system is answered on the link it was last heard on."""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Sequence
from typing import Any

from gcs.link.connection import MavLink
from gcs.link.dispatch import ANY, Dispatcher

log = logging.getLogger(__name__)


class Router:
    def __init__(self, links: Sequence[MavLink], dispatcher: Dispatcher) -> None:
        if not links:
            raise ValueError("Router needs at least one link")
        self.links = tuple(links)
        self.dispatcher = dispatcher
        self._by_name = {link.name: link for link in self.links}
        self._link_of: dict[int, MavLink] = {}
        dispatcher.subscribe(ANY, self._learn)
        # One transfer at a time per vehicle: the vehicle serves one upload at a time, and two
        # machines reading the same replies would confuse each other.
        self._locks: dict[int, asyncio.Lock] = {}

    def _learn(self, msg: Any, link_name: str) -> None:
        link = self._by_name.get(link_name)
        if link is not None:
            self._link_of[msg.get_srcSystem()] = link

    def link_of(self, system_id: int) -> MavLink | None:
        return self._link_of.get(system_id)

    def send_to(self, system_id: int, msg: Any) -> None:
        """Send where ``system_id`` was heard; on every link if it never was."""
        link = self._link_of.get(system_id)
        for each in (link,) if link is not None else self.links:
            each.send(msg)

    def broadcast(self, msg: Any) -> None:
        for link in self.links:
            link.send(msg)

    def lock_for(self, system_id: int) -> asyncio.Lock:
        return self._locks.setdefault(system_id, asyncio.Lock())

    def close(self) -> None:
        for link in self.links:
            link.close()
