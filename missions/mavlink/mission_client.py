"""Client side of the MAVLink mission protocol (GCS, onboard agent): upload, download, clear.

Pure state machines: no sockets, no asyncio, no clock of their own. A link feeds every received
message to ``on_message(msg, now_s)``, calls ``on_tick(now_s)`` periodically (or at
``next_deadline_s``) and sends whatever comes back with ``mav.send(msg)``. ``now_s`` is wall time
in seconds from any monotonic origin. Every machine is one transfer: make a new one per attempt.

``missions.mavlink.driver.drive`` is that loop, for the GCS and the agent alike; a link routes
the target's mission-protocol messages into its inbox::

    up = UploadClient(rows, target_system=1, target_component=1,
                      source_system=mav.srcSystem, source_component=mav.srcComponent)
    await drive(up, inbox=inbox, send=mav.send)
    rows = up.result.unwrap()  # raises MissionTransferError on failure
    estimate = up.rtt  # the link's round trip so far: pass it as rtt= to the next transfer

Waits are the link's retransmission timeout (``missions.mavlink.rtt``), measured from the
transfer's own exchanges; a transfer fails with TIMEOUT at ``give_up_at_s`` (or
``timeouts.transfer_timeout_s`` after ``start``), however many retries that took.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Required, TypedDict, Unpack

from missions.commands import MissionType
from missions.errors import MissionsError
from missions.items import ItemRow
from missions.mavlink import codec
from missions.mavlink.codec import MISSION_TYPE_ALL, MISSION_TYPES, Message, Received
from missions.mavlink.rtt import RttEstimate
from missions.mavlink.transfer import (
    Failed,
    FailureReason,
    MissionResult,
    ProtocolTimeouts,
    Stage,
    Succeeded,
    TransferResult,
)

DEFAULT_TIMEOUTS = ProtocolTimeouts()
BOOTSTRAP_EXCHANGES = 3  # an upload on an unmeasured link: the shortest of these is its first
_REQUESTS = frozenset({"MISSION_REQUEST_INT", "MISSION_REQUEST"})
# Every message either client takes: route these to the machine of a transfer in progress.
MISSION_MESSAGES = frozenset({"MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ACK", *_REQUESTS})


class TransferLink(TypedDict, total=False):
    """Who a transfer speaks to and as whom, and its timing: the keyword arguments every
    operation takes (the addresses are required)."""

    target_system: Required[int]
    target_component: Required[int]
    source_system: Required[int]
    source_component: Required[int]
    mission_type: int
    timeouts: ProtocolTimeouts
    rtt: RttEstimate | None
    give_up_at_s: float | None


class _Transfer:
    """Addressing, the retransmission timer, round-trip measurement and the outcome, common to
    the three operations.

    ``rtt``: what is known of the link's round trip (a new estimate when None); the machine
    measures every exchange that was not repeated and exposes the updated estimate as ``rtt``,
    so a caller can hand it to the next transfer on the same link. ``give_up_at_s``: when the
    transfer fails with TIMEOUT (on the ``now_s`` clock); None: ``transfer_timeout_s`` after
    ``start``. ``frames_sent`` and ``frames_repeated`` count what the machine sent and how much
    of it was a retransmission.
    """

    ALLOWED_TYPES: frozenset[int] = MISSION_TYPES  # the mission types the operation takes

    def __init__(
        self, *, target_system: int, target_component: int,
        mission_type: int = MissionType.MISSION, timeouts: ProtocolTimeouts = DEFAULT_TIMEOUTS,
        source_system: int, source_component: int, rtt: RttEstimate | None = None,
        give_up_at_s: float | None = None,
    ) -> None:
        if int(mission_type) not in self.ALLOWED_TYPES:
            allowed = sorted(self.ALLOWED_TYPES)
            raise MissionsError(f"mission_type: not one of {allowed} (got {mission_type!r})")
        self.target_system = target_system
        self.target_component = target_component
        self.mission_type = int(mission_type)
        self.timeouts = timeouts
        self.rtt = RttEstimate(settings=timeouts.rtt) if rtt is None else rtt
        self.give_up_at_s = give_up_at_s
        self.frames_sent = 0
        self.frames_repeated = 0
        self._source = (source_system, source_component)
        self._result: TransferResult | None = None
        self._started = False
        self._started_s = 0.0
        self._deadline_s: float | None = None
        self._retries = 0
        self._stage = Stage.COUNT
        # The exchange being timed: when its message was first sent, and whether it was repeated.
        self._probe_s: float | None = None
        self._probe_repeated = False
        self._last_copy_s = 0.0  # when the awaited message was last sent

    @property
    def done(self) -> bool:
        return self._result is not None

    @property
    def result(self) -> TransferResult | None:
        """None while running; then Succeeded or Failed."""
        return self._result

    @property
    def next_deadline_s(self) -> float | None:
        """When ``on_tick`` next has something to do (None once done)."""
        if self.done or self._deadline_s is None:
            return None
        return min(self._deadline_s, self._give_up_s())

    def _give_up_s(self) -> float:
        if self.give_up_at_s is not None:
            return self.give_up_at_s
        return self._started_s + self.timeouts.transfer_timeout_s

    def _begin(self, now_s: float) -> None:
        self._started = True
        self._started_s = now_s

    def _out(self, factory: Callable[..., Message], *args: int) -> Message:
        return factory(
            *args, target_system=self.target_system, target_component=self.target_component
        )

    def _sent(self, msgs: list[Message], *, repeat: bool = False) -> list[Message]:
        self.frames_sent += len(msgs)
        if repeat:
            self.frames_repeated += len(msgs)
        return msgs

    def _from_peer(self, msg: Received) -> bool:
        """Only the target's replies, addressed to us, about our mission type, count."""
        if self.done or not self._started:
            return False
        src_system, src_component = codec.sender(msg)
        if src_system != self.target_system:
            return False
        if self.target_component != 0 and src_component != self.target_component:
            return False
        if not codec.addressed_to(msg, *self._source):
            return False
        return int(getattr(msg, "mission_type", 0)) == self.mission_type

    def _probe(self, now_s: float) -> None:
        """A new exchange starts now: its answer will measure the round trip."""
        self._probe_s = now_s
        self._probe_repeated = False
        self._last_copy_s = now_s

    def _answered(self, now_s: float, *, at_most_s: float = math.inf) -> None:
        """The awaited answer came: a measurement, unless the question was repeated (Karn) or
        the answer took longer than ``at_most_s``; after a repeat, the back-off ends if the
        answer came within the timeout without back-off of the last copy."""
        if self._probe_s is not None and not self._probe_repeated:
            sample_s = now_s - self._probe_s
            if sample_s <= at_most_s:
                self.rtt = self.rtt.sampled(sample_s)
        elif now_s - self._last_copy_s <= self.rtt.base_rto_s:
            self.rtt = self.rtt.settled()
        self._probe_s = None

    def _arm(self, now_s: float, *, rtos: float = 1.0, reset: bool) -> None:
        self._deadline_s = now_s + rtos * self.rtt.rto_s
        if reset:
            self._retries = 0

    def _finish(self, result: TransferResult) -> None:
        self._result = result
        self._deadline_s = None

    def _fail(self, reason: FailureReason, detail: str, *, ack_code: int = -1) -> None:
        self._finish(Failed(reason=reason, stage=self._stage, detail=detail, ack_code=ack_code))

    def _expired(self, now_s: float) -> bool:
        """True when the wait ran out and a retry is due (the timeout is then backed off);
        fails the transfer once its overall time is spent."""
        if self.done or self._deadline_s is None:
            return False
        if now_s >= self._give_up_s():
            self._fail(FailureReason.TIMEOUT,
                       f"no answer within {self._give_up_s() - self._started_s:.3g} s "
                       f"({self._retries} retries, last timeout {self.rtt.rto_s:.3g} s)")
            return False
        if now_s < self._deadline_s:
            return False
        self._retries += 1
        self._probe_repeated = True
        self._last_copy_s = now_s
        self.rtt = self.rtt.backed_off()
        return True

    def _cancel_ack(self) -> Message:
        return self._out(codec.ack, MissionResult.OPERATION_CANCELLED, self.mission_type)

    def cancel(self, now_s: float) -> list[Message]:
        """Give up; tells the other side so it returns to idle at once."""
        if self.done or not self._started:
            return []
        self._fail(FailureReason.CANCELLED, "cancelled by the caller")
        return self._sent([self._cancel_ack()])


class UploadClient(_Transfer):
    """MISSION_COUNT -> answer each MISSION_REQUEST_INT (or legacy MISSION_REQUEST) with
    MISSION_ITEM_INT -> MISSION_ACK. ``rows`` are numbered 0..n-1; n = 0 clears the type.

    The vehicle drives the retries while items flow: it requests an item again when it has not
    arrived. A request that comes within one smoothed round trip of our sending that item
    crossed it on the way and is not answered again; a later one is. Our own timer resends
    MISSION_COUNT (before the first request); after two timeouts without a request it sends the
    last item again together with the next one (whichever the vehicle waits for, it takes: a
    vehicle accepts the item it expects and ignores another, so a lost request costs our
    timeout instead of the vehicle's re-request period); and while the final ACK is awaited it
    resends the last item after one timeout (a vehicle that sees it again repeats a lost ACK).
    """

    def __init__(self, rows: Sequence[ItemRow], **link: Unpack[TransferLink]) -> None:
        super().__init__(**link)
        self.rows = tuple(rows)
        for index, row in enumerate(self.rows):
            if row.seq != index:
                raise MissionsError(
                    f"rows[{index}].seq: rows must be numbered 0..n-1 (got {row.seq!r})"
                )
            if row.mission_type != self.mission_type:
                raise MissionsError(
                    f"rows[{index}].mission_type: must be {self.mission_type}"
                    f" (got {row.mission_type!r})"
                )
        self._highest_sent = -1
        self._last_sent: Message | None = None
        self._item_sent_s: dict[int, float] = {}  # seq -> when it was last sent
        self._shortest_s = math.inf  # the shortest request delay of a clean exchange
        self._clean = 0  # clean exchanges so far

    def start(self, now_s: float) -> list[Message]:
        self._begin(now_s)
        self._stage = Stage.COUNT
        self._last_sent = self._out(codec.count, len(self.rows), self.mission_type)
        self._probe(now_s)
        self._arm(now_s, reset=True)
        return self._sent([self._last_sent])

    def on_message(self, msg: Received, now_s: float) -> list[Message]:
        if not self._from_peer(msg):
            return []
        kind = msg.get_type()
        if kind in _REQUESTS:
            return self._on_request(int(msg.seq), now_s)
        if kind == "MISSION_ACK":
            self._on_ack(int(msg.type), now_s)
        return []

    def _on_request(self, seq: int, now_s: float) -> list[Message]:
        if not 0 <= seq < len(self.rows):
            detail = f"vehicle requested seq {seq} of {len(self.rows)}"
            self._fail(FailureReason.PROTOCOL_ERROR, detail)
            return self._sent([self._cancel_ack()])
        if self._highest_sent < 0 and seq != 0:
            # A request left over from an abandoned upload: the vehicle has not seen our COUNT
            # yet. Answering it would splice our items onto the old upload's first ones.
            self._last_sent = self._out(codec.count, len(self.rows), self.mission_type)
            self._probe_repeated = True
            self._arm(now_s, reset=False)
            return self._sent([self._last_sent], repeat=True)
        repeat = seq <= self._highest_sent
        crossed = now_s - self._item_sent_s.get(seq, -math.inf) < self._trip_s()
        if repeat and crossed:
            return []  # sent before our answer could have arrived: it crossed that answer
        if not repeat and crossed:
            # The request for the item our timer sent ahead: it crossed that item.
            self._probe_repeated = True
            self._advance(seq, now_s)
            return []
        if not repeat:
            # The request for the next item answers the previous one; one later than our timeout
            # may be the vehicle's own re-request after a loss, so it measures nothing.
            if self._probe_s is not None and not self._probe_repeated:
                self._shortest_s = min(self._shortest_s, now_s - self._probe_s)
                self._clean += 1
                if not self.rtt.measured and self._clean >= BOOTSTRAP_EXCHANGES:
                    # The shortest of several delays is a round trip unless every one of them
                    # was a re-request: the first measurement of an unmeasured link.
                    self.rtt = self.rtt.sampled(self._shortest_s)
            self._answered(now_s, at_most_s=self._sample_limit_s())
            self._probe(now_s)
        else:
            self._probe_repeated = True
            self._last_copy_s = now_s
        # Any valid request is progress, even a repeat: the vehicle drives the retries here.
        self._advance(seq, now_s, reset=not repeat)
        self._item_sent_s[seq] = now_s
        return self._sent([self._last_sent], repeat=repeat)

    def _sample_limit_s(self) -> float:
        """The longest request delay that counts as a round trip: the timeout without back-off,
        since a later request may be the vehicle's own re-request after a loss. Before anything
        is measured nothing bounds that: the first measurement is then the shortest delay of
        the first BOOTSTRAP_EXCHANGES clean exchanges."""
        return self.rtt.base_rto_s if self.rtt.measured else -math.inf

    def _trip_s(self) -> float:
        """One round trip, to tell a crossing request: SRTT, or before any measurement the
        shortest request delay seen in this upload (0 before that: answer every request)."""
        if self.rtt.measured:
            return self.rtt.srtt_s
        return 0.0 if math.isinf(self._shortest_s) else self._shortest_s

    def _fail(self, reason: FailureReason, detail: str, *, ack_code: int = -1) -> None:
        if self.rows and len(self.rows) - 1 in self._item_sent_s:
            self._stage = Stage.ACK  # the last item went out (perhaps ahead): outcome unknown
        super()._fail(reason, detail, ack_code=ack_code)

    def _item(self, seq: int) -> Message:
        return codec.row_to_item_int(
            self.rows[seq], target_system=self.target_system, target_component=self.target_component
        )

    def _advance(self, seq: int, now_s: float, *, reset: bool = False) -> None:
        """Item ``seq`` is the one the vehicle asked for last; arm the timer for what follows."""
        self._highest_sent = max(self._highest_sent, seq)
        self._stage = Stage.ACK if self._highest_sent == len(self.rows) - 1 else Stage.ITEMS
        self._last_sent = self._item(seq)
        self._arm(now_s, rtos=2.0 if self._stage is Stage.ITEMS else 1.0, reset=reset)

    def _on_ack(self, code: int, now_s: float) -> None:
        if code != MissionResult.ACCEPTED:
            self._fail(FailureReason.ACK_ERROR, "vehicle refused the upload", ack_code=code)
        elif not self.rows or len(self.rows) - 1 in self._item_sent_s:  # perhaps sent ahead
            self._answered(now_s, at_most_s=self._sample_limit_s())
            self._finish(Succeeded(rows=self.rows))
        else:
            self._fail(
                FailureReason.PROTOCOL_ERROR,
                f"ACCEPTED after {self._highest_sent + 1} of {len(self.rows)} items",
            )

    def on_tick(self, now_s: float) -> list[Message]:
        if not self._expired(now_s) or self._last_sent is None:
            return []
        # Resending the last item is harmless: the vehicle ignores a stale one, and re-ACKs a
        # repeated last item if its ACCEPTED was lost.
        if self._highest_sent >= 0:
            self._item_sent_s[self._highest_sent] = now_s
        stage = self._stage
        self._arm(now_s, rtos=2.0 if stage is Stage.ITEMS else 1.0, reset=False)
        out = self._sent([self._last_sent], repeat=True)
        ahead = self._highest_sent + 1
        if stage is Stage.ITEMS and 0 < ahead < len(self.rows):
            # The request for it may be what was lost; a vehicle not yet there ignores it.
            first = ahead not in self._item_sent_s
            self._item_sent_s[ahead] = now_s
            out += self._sent([self._item(ahead)], repeat=not first)
        return out


class DownloadClient(_Transfer):
    """MISSION_REQUEST_LIST -> MISSION_COUNT -> MISSION_REQUEST_INT each -> MISSION_ITEM_INT ->
    send MISSION_ACK. ``result.rows`` are the rows exactly as received. The client drives every
    retry here, one timeout after its last request."""

    def __init__(self, **link: Unpack[TransferLink]) -> None:
        super().__init__(**link)
        self._count = -1
        self._rows: list[ItemRow] = []

    def start(self, now_s: float) -> list[Message]:
        self._begin(now_s)
        self._stage = Stage.REQUEST_LIST
        self._probe(now_s)
        self._arm(now_s, reset=True)
        return self._sent([self._out(codec.request_list, self.mission_type)])

    def _request_next(self) -> Message:
        return self._out(codec.request_int, len(self._rows), self.mission_type)

    def _accepted(self) -> Message:
        return self._out(codec.ack, MissionResult.ACCEPTED, self.mission_type)

    def on_message(self, msg: Received, now_s: float) -> list[Message]:
        if not self._from_peer(msg):
            return []
        kind = msg.get_type()
        if kind == "MISSION_COUNT" and self._stage is Stage.REQUEST_LIST:
            self._answered(now_s)
            self._count = int(msg.count)
            if self._count == 0:
                self._finish(Succeeded(rows=()))
                return self._sent([self._accepted()])
            self._stage = Stage.ITEMS
            self._probe(now_s)
            self._arm(now_s, reset=True)
            return self._sent([self._request_next()])
        if kind == "MISSION_ITEM_INT" and self._stage is Stage.ITEMS:
            return self._on_item(msg, now_s)
        if kind == "MISSION_ACK" and int(msg.type) != MissionResult.ACCEPTED:
            code = int(msg.type)
            self._fail(FailureReason.ACK_ERROR, "vehicle refused the download", ack_code=code)
        return []

    def _on_item(self, msg: Received, now_s: float) -> list[Message]:
        seq = int(msg.seq)
        if seq < len(self._rows):
            return []  # a duplicate answer to a repeated request
        if seq > len(self._rows):
            self._probe_repeated = True
            return self._sent([self._request_next()], repeat=True)
        self._answered(now_s)
        self._rows.append(codec.item_int_to_row(msg))
        if len(self._rows) == self._count:
            self._finish(Succeeded(rows=tuple(self._rows)))
            return self._sent([self._accepted()])
        self._probe(now_s)
        self._arm(now_s, reset=True)
        return self._sent([self._request_next()])

    def on_tick(self, now_s: float) -> list[Message]:
        if not self._expired(now_s):
            return []
        self._arm(now_s, reset=False)
        if self._stage is Stage.REQUEST_LIST:
            return self._sent([self._out(codec.request_list, self.mission_type)], repeat=True)
        return self._sent([self._request_next()], repeat=True)


class ClearClient(_Transfer):
    """MISSION_CLEAR_ALL -> MISSION_ACK. ``mission_type`` may be MAV_MISSION_TYPE_ALL (255)."""

    ALLOWED_TYPES = MISSION_TYPES | {MISSION_TYPE_ALL}

    def start(self, now_s: float) -> list[Message]:
        self._begin(now_s)
        self._stage = Stage.CLEAR
        self._probe(now_s)
        self._arm(now_s, reset=True)
        return self._sent([self._out(codec.clear_all, self.mission_type)])

    def on_message(self, msg: Received, now_s: float) -> list[Message]:
        if not self._from_peer(msg) or msg.get_type() != "MISSION_ACK":
            return []
        self._answered(now_s)
        if int(msg.type) == MissionResult.ACCEPTED:
            self._finish(Succeeded(rows=()))
        else:
            self._fail(FailureReason.ACK_ERROR, "vehicle refused the clear", ack_code=int(msg.type))
        return []

    def on_tick(self, now_s: float) -> list[Message]:
        if not self._expired(now_s):
            return []
        self._arm(now_s, reset=False)
        return self._sent([self._out(codec.clear_all, self.mission_type)], repeat=True)
