"""An in-process MAVLink bus for driving the mission machines against each other.

Every message is packed by its sender's MAVLink and parsed by each receiver's, so headers,
float32 rounding and NaN bits are what a real link would give. The bus is shared (like one UDP
segment): each endpoint sees every other endpoint's traffic and must filter by target itself.
``drop(sender, msg)`` decides which messages are lost; the clock is the bus's ``now_s``.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

os.environ["MAVLINK20"] = "1"

import numpy as np

from missions.mavlink import uav_replan_dialect as mavlink

Message = mavlink.MAVLink_message


class Machine(Protocol):
    def on_message(self, msg: Message, now_s: float) -> list[Message]: ...
    def on_tick(self, now_s: float) -> list[Message]: ...


@dataclass(slots=True)
class Endpoint:
    name: str
    machine: Machine | None
    tx: mavlink.MAVLink
    rx: mavlink.MAVLink


@dataclass(frozen=True, slots=True, kw_only=True)
class Sent:
    now_s: float
    sender: str
    kind: str
    fields: Mapping[str, object]
    dropped: bool


def never(sender: str, msg: Any) -> bool:
    return False


@dataclass(slots=True)
class Bus:
    drop: Callable[[str, Any], bool] = never
    now_s: float = 0.0
    log: list[Sent] = field(default_factory=list)
    endpoints: dict[str, Endpoint] = field(default_factory=dict)

    def add(self, name: str, machine: Machine | None, *, system: int, component: int) -> None:
        self.endpoints[name] = Endpoint(
            name=name,
            machine=machine,
            tx=mavlink.MAVLink(None, srcSystem=system, srcComponent=component),
            rx=mavlink.MAVLink(None, srcSystem=system, srcComponent=component),
        )

    def attach(self, name: str, machine: Machine | None) -> None:
        """Swap the machine behind an endpoint (None: the endpoint falls silent)."""
        self.endpoints[name].machine = machine

    def send(self, sender: str, msgs: list[Message]) -> None:
        """Deliver at once, and deliver the answers, until the bus is quiet."""
        queue = [(sender, m) for m in msgs]
        while queue:
            src, msg = queue.pop(0)
            lost = self.drop(src, msg)
            self.log.append(
                Sent(
                    now_s=self.now_s,
                    sender=src,
                    kind=msg.get_type(),
                    fields=msg.to_dict(),
                    dropped=lost,
                )
            )
            if lost:
                continue
            data = msg.pack(self.endpoints[src].tx)
            for dst in self.endpoints.values():
                if dst.name == src or dst.machine is None:
                    continue
                for received in dst.rx.parse_buffer(bytearray(data)) or []:
                    queue.extend(
                        (dst.name, out) for out in dst.machine.on_message(received, self.now_s)
                    )

    def run(
        self, *, until_s: float, step_s: float = 0.05, stop: Callable[[], bool] = lambda: False
    ) -> None:
        """Advance the clock, ticking every machine, until ``stop()`` or ``until_s``."""
        while self.now_s < until_s and not stop():
            self.now_s = round(self.now_s + step_s, 9)
            for ep in list(self.endpoints.values()):
                if ep.machine is not None:
                    self.send(ep.name, ep.machine.on_tick(self.now_s))

    def sent(self, kind: str, *, sender: str | None = None, **match: object) -> list[Sent]:
        return [
            s
            for s in self.log
            if s.kind == kind
            and (sender is None or s.sender == sender)
            and all(s.fields.get(k) == v for k, v in match.items())
        ]


def drop_first(
    kind: str, *, times: int = 1, sender: str | None = None, **match: object
) -> Callable[[str, Any], bool]:
    """A drop rule that loses the first ``times`` messages of ``kind`` matching ``match``."""
    left = [times]

    def rule(src: str, msg: Any) -> bool:
        if msg.get_type() != kind or (sender is not None and src != sender):
            return False
        if any(getattr(msg, k) != v for k, v in match.items()):
            return False
        if left[0] > 0:
            left[0] -= 1
            return True
        return False

    return rule


class Probe:
    """A machine that only records what reaches it: for poking one side by hand."""

    def __init__(self) -> None:
        self.inbox: list[Any] = []

    def on_message(self, msg: Any, now_s: float) -> list[Message]:
        self.inbox.append(msg)
        return []

    def on_tick(self, now_s: float) -> list[Message]:
        return []

    def of(self, kind: str) -> list[Any]:
        return [m for m in self.inbox if m.get_type() == kind]


def random_loss(rng: np.random.Generator, loss: float) -> Callable[[str, Any], bool]:
    """A drop rule that loses each message with probability ``loss``."""

    def rule(src: str, msg: Any) -> bool:
        return bool(rng.random() < loss)

    return rule
