"""Who a listening UDP link answers: peers that authenticated or are configured, while they talk.

A listening link (``udpin:``, the simulator's ``udpin`` links) cannot know its peers in advance:
it learns them from what arrives. pymavlink's udpin answers every address that ever sent it a
datagram, garbage included, forever; so does a naive router. Here a sender becomes a peer only
when a frame from it passed the parser and the link's signing check and

- on a signed link, that frame carried a signature that verified (``msg.get_signed()``); an
  unsigned frame a policy lets through (a HEARTBEAT allowed unsigned, an ``accept_unsigned``
  link) does not make its sender a peer unless its identity is configured as well;
- on an unsigned link (or for such an unsigned frame), the frame's (system id, component id) is
  one the link is configured to trust (``PeerPolicy.identities``; system or component 0 matches
  any).

Configured addresses (``PeerPolicy.addresses``) are always answered. A learnt peer silent for
``forget_after_s`` (10 s) is forgotten, and at most ``max_peers`` are kept (the longest silent
goes first), so a flood of spoofed sources can neither aim the link at third parties for long nor
grow its memory. What is not answered is never amplified: an unauthenticated sender gets
nothing back.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

log = logging.getLogger(__name__)

Address = tuple[str, int]
Identity = tuple[int, int]  # (system id, component id); 0 in either place matches any
ANY = 0
FORGET_AFTER_S = 10.0
MAX_PEERS = 64


def parse_address(text: str) -> Address:
    """``HOST:PORT`` as an address; ValueError naming the value."""
    host, colon, port = text.strip().rpartition(":")
    if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"peer address {text!r}: expected HOST:PORT with a port 1..65535")
    return host, int(port)


def parse_identity(text: str) -> Identity:
    """``SYSID:COMPID`` (0 in either place: any) as an identity; ValueError naming the value."""
    system, colon, component = text.strip().partition(":")
    if not (colon and system.isdigit() and component.isdigit()
            and int(system) <= 255 and int(component) <= 255):
        raise ValueError(f"peer identity {text!r}: expected SYSID:COMPID, each 0..255 "
                         f"(0: any)")
    return int(system), int(component)


class BadPeerSetting(ValueError):
    """A malformed ``peers`` or ``trusted`` setting: names the setting and the value."""

    def __init__(self, message: str, *, field: str, value: str) -> None:
        super().__init__(message)
        self.field, self.value = field, value


def check_configured(*, peers: Iterable[str], trusted: Iterable[str]) -> None:
    """Every operator-configured ``HOST:PORT`` and ``SYSID:COMPID`` parses (BadPeerSetting)."""
    for field_name, parse, texts in (("peers", parse_address, peers),
                                     ("trusted", parse_identity, trusted)):
        for text in texts:
            try:
                parse(text)
            except ValueError as exc:
                raise BadPeerSetting(str(exc), field=field_name, value=text) from exc


@dataclass(frozen=True, slots=True, kw_only=True)
class PeerPolicy:
    """What makes a sender a peer of one listening link (see the module docstring)."""

    addresses: frozenset[Address] = field(default_factory=frozenset)
    identities: frozenset[Identity] = field(default_factory=frozenset)
    forget_after_s: float = FORGET_AFTER_S
    max_peers: int = MAX_PEERS

    def __post_init__(self) -> None:
        if not self.forget_after_s > 0:
            raise ValueError(f"PeerPolicy.forget_after_s: must be > 0 (got {self.forget_after_s})")
        if self.max_peers < 1:
            raise ValueError(f"PeerPolicy.max_peers: must be >= 1 (got {self.max_peers})")
        bad = [i for i in self.identities if not all(0 <= x <= 255 for x in i)]
        if bad:
            raise ValueError(f"PeerPolicy.identities: ids must be 0..255 (got {bad})")

    @classmethod
    def of(cls, *, addresses: Iterable[Address] = (), identities: Iterable[Identity] = (),
           forget_after_s: float = FORGET_AFTER_S) -> PeerPolicy:
        return cls(addresses=frozenset((str(h), int(p)) for h, p in addresses),
                   identities=frozenset((int(s), int(c)) for s, c in identities),
                   forget_after_s=forget_after_s)

    def with_configured(self, *, addresses: Iterable[str] = (), identities: Iterable[str] = ()
                        ) -> PeerPolicy:
        """This policy plus the operator's ``HOST:PORT`` addresses and ``SYSID:COMPID``
        identities (ValueError naming a malformed one)."""
        return PeerPolicy(
            addresses=self.addresses | {parse_address(a) for a in addresses},
            identities=self.identities | {parse_identity(i) for i in identities},
            forget_after_s=self.forget_after_s, max_peers=self.max_peers)

    def trusts_identity(self, system_id: int, component_id: int) -> bool:
        return any(s in (ANY, system_id) and c in (ANY, component_id)
                   for s, c in self.identities)


class PeerTable:
    """The peers of one listening link: ``heard`` after each accepted frame, ``targets`` to send.

    ``clock`` is monotonic seconds (tests inject one). Counters: ``admitted`` frames that made or
    kept a peer, ``ignored`` accepted frames whose sender stays unanswered, ``forgotten`` peers
    dropped for silence or to make room.
    """

    def __init__(self, policy: PeerPolicy, *, signed: bool, label: str = "",
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.policy = policy
        self.signed = signed
        self.label = label
        self._clock = clock
        self._last_heard: dict[Address, float] = {}
        self.admitted = 0
        self.ignored = 0
        self.forgotten = 0

    def authenticates(self, msg: Any) -> bool:
        """True if this accepted frame makes its sender a peer."""
        if self.signed and msg.get_signed():
            return True
        return self.policy.trusts_identity(msg.get_srcSystem(), msg.get_srcComponent())

    def heard(self, address: Address, msg: Any) -> bool:
        """Record an accepted frame from ``address``; True if its sender is (now) a peer."""
        address = (str(address[0]), int(address[1]))
        if not self.authenticates(msg):
            self.ignored += 1
            return False
        self.admitted += 1
        if address not in self._last_heard:
            self._prune(self._clock())
            if len(self._last_heard) >= self.policy.max_peers:
                oldest = min(self._last_heard, key=self._last_heard.__getitem__)
                del self._last_heard[oldest]
                self.forgotten += 1
                log.warning("event=peer_evicted link=%s peer=%s:%d: %d peers already",
                            self.label, *oldest, self.policy.max_peers)
            log.info("event=peer_added link=%s peer=%s:%d sender=%d/%d", self.label, *address,
                     msg.get_srcSystem(), msg.get_srcComponent())
        self._last_heard[address] = self._clock()
        return True

    def _prune(self, now_s: float) -> None:
        limit = self.policy.forget_after_s
        for address, heard_s in list(self._last_heard.items()):
            if now_s - heard_s > limit:
                del self._last_heard[address]
                self.forgotten += 1
                log.info("event=peer_forgotten link=%s peer=%s:%d silent_s=%.1f", self.label,
                         *address, now_s - heard_s)

    def targets(self) -> list[Address]:
        """Where to send: the configured addresses and the peers heard within the window."""
        self._prune(self._clock())
        out = list(self.policy.addresses)
        out.extend(a for a in self._last_heard if a not in self.policy.addresses)
        return out

    def knows(self, address: Address) -> bool:
        return (str(address[0]), int(address[1])) in self.targets()
