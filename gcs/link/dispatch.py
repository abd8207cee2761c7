"""A table of handlers keyed by message type: how every received message reaches its users."""

from __future__ import annotations

import logging
from collections import defaultdict
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import Any

log = logging.getLogger(__name__)

Handler = Callable[[Any, str], None]  # (message, name of the link it came in on)
ANY = "*"


class Dispatcher:
    """``{msg_type: [handler, ...]}``; handlers run on the event loop and must not block.

    ``ANY`` subscribes to every message (the router learns where each system is heard).
    """

    def __init__(self) -> None:
        self._table: dict[str, list[Handler]] = defaultdict(list)

    def subscribe(self, msg_type: str, handler: Handler) -> Callable[[], None]:
        """Add a handler; returns the function that removes it again."""
        self._table[msg_type].append(handler)

        def unsubscribe() -> None:
            handlers = self._table.get(msg_type, [])
            if handler in handlers:
                handlers.remove(handler)

        return unsubscribe

    @contextmanager
    def subscribed(self, msg_types: Iterable[str], handler: Handler) -> Iterator[None]:
        undo = [self.subscribe(t, handler) for t in msg_types]
        try:
            yield
        finally:
            for u in undo:
                u()

    def dispatch(self, msg: Any, link_name: str) -> None:
        # A copy: a handler may unsubscribe itself (a finished transfer) while we iterate.
        for handler in [*self._table.get(ANY, ()), *self._table.get(msg.get_type(), ())]:
            try:
                handler(msg, link_name)
            except Exception:
                # One faulty consumer must not take the receive loop (and every vehicle) down.
                log.exception("handler %r failed on %s", handler, msg.get_type())
