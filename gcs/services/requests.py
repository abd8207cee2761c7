"""The requests in progress and answered, per vehicle, and the one way statuses are sent.

The agent repeats a request (same id) until it hears a REPLAN_STATUS for it, so a repeat is
answered with the latest status rather than planned again. It stops repeating at the first status
(RECEIVED), so a lost final status (UPLOADED, NO_PLAN, REFUSED) would never be asked for again:
the keep-alive repeats a final status for ``final_repeat_s`` after it was booked (every
keep-alive period), as it repeats the statuses of requests in progress. Repeats are idempotent
at the agent (a second UPLOADED for the request it is verifying or has resumed changes nothing).
What the daemon decides is also told to the operator, once, in STATUSTEXT (``Replies.tell``).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, replace
from enum import Enum

from gcs.link.messages import ReceivedRequest, statustext_msg
from gcs.link.router import Router
from gcs.services.events import ReplanEntry, ReplanHistory, log_event
from gcs.services.operator import Decision, operator_messages
from missions.mavlink.replan import ReplanReason, ReplanState, ReplanStatus
from missions.mavlink.replan_codec import status_msg

log = logging.getLogger(__name__)

FINAL = frozenset({ReplanState.UPLOADED, ReplanState.NO_PLAN, ReplanState.REFUSED})


@dataclass(frozen=True, slots=True, kw_only=True)
class Status:
    system_id: int
    component_id: int  # the agent's, where statuses go
    request_id: int
    state: ReplanState
    reason: ReplanReason = ReplanReason.NONE
    item_count: int = 0
    crc32: int = 0
    reward: float = math.nan
    received_at_s: float = 0.0
    detail: str = ""

    @property
    def final(self) -> bool:
        return self.state in FINAL


class Verdict(Enum):
    NEW = "new"
    REPEAT = "repeat"
    STALE = "stale"
    BUSY = "busy"


def _older(a: int, b: int) -> bool:
    """uint16 request ids: a is older than b (wrap-around aware)."""
    return a != b and ((b - a) & 0xFFFF) < 0x8000


FINAL_REPEAT_S = 3.0


class RequestBook:
    def __init__(self, *, final_repeat_s: float = FINAL_REPEAT_S) -> None:
        if not (math.isfinite(final_repeat_s) and final_repeat_s >= 0):
            raise ValueError(f"final_repeat_s must be >= 0, got {final_repeat_s!r}")
        self.final_repeat_s = final_repeat_s
        self._latest: dict[int, Status] = {}  # per vehicle: the newest request's status
        self._final_at: dict[int, float] = {}  # per vehicle: when its final status was booked

    def classify(self, req: ReceivedRequest) -> tuple[Verdict, Status | None]:
        last = self._latest.get(req.system_id)
        if last is None:
            return Verdict.NEW, None
        if last.request_id == req.request_id:
            return Verdict.REPEAT, last
        if _older(req.request_id, last.request_id):
            return Verdict.STALE, last
        if not last.final:
            return Verdict.BUSY, last
        return Verdict.NEW, last

    def set(self, status: Status, *, now_s: float = -math.inf) -> None:
        self._latest[status.system_id] = status
        if status.final:
            self._final_at[status.system_id] = now_s
        else:
            self._final_at.pop(status.system_id, None)

    def get(self, system_id: int) -> Status | None:
        return self._latest.get(system_id)

    def active(self) -> list[Status]:
        return [s for s in self._latest.values() if not s.final]

    def to_repeat(self, now_s: float) -> list[Status]:
        """What the keep-alive sends again: requests in progress, and final statuses booked
        less than ``final_repeat_s`` ago."""
        return [s for s in self._latest.values() if not s.final
                or now_s - self._final_at.get(s.system_id, -math.inf) < self.final_repeat_s]


class Replies:
    """Sends every REPLAN_STATUS: books it, logs it, records it for the console."""

    def __init__(self, router: Router, book: RequestBook, history: ReplanHistory) -> None:
        self.router = router
        self.book = book
        self.history = history

    def send(self, status: Status, *, now_s: float, remember: bool = True) -> None:
        if remember:
            self.book.set(status, now_s=now_s)
        self.resend(status)
        latency = now_s - status.received_at_s if status.final else None
        self._note(status, latency)

    def _note(self, status: Status, latency: float | None) -> None:
        self.history.record(ReplanEntry(
            system_id=status.system_id, request_id=status.request_id,
            state=status.state.name.lower(), reason=status.reason.name.lower(),
            reward=status.reward, item_count=status.item_count, latency_s=latency,
            detail=status.detail))
        fields: dict[str, object] = {"sysid": status.system_id, "request": status.request_id,
                                     "state": status.state.name.lower()}
        if status.reason is not ReplanReason.NONE:
            fields["reason"] = status.reason.name.lower()
        if status.state is ReplanState.UPLOADED:
            fields.update(items=status.item_count, crc32=f"{status.crc32:08x}",
                          reward=status.reward)
        if latency is not None:
            fields["latency_s"] = round(latency, 3)
        if status.detail:
            fields["detail"] = status.detail
        level = logging.WARNING if status.state is ReplanState.REFUSED else logging.INFO
        log_event(log, "replan_status", level=level, **fields)

    def resend(self, status: Status) -> None:
        """The booked status again (a repeated request, the keep-alive): no new log line."""
        self.router.send_to(status.system_id, status_msg(
            ReplanStatus(request_id=status.request_id, state=status.state,
                         item_count=status.item_count, mission_crc32=status.crc32,
                         reward=status.reward, reason=status.reason),
            target_system=status.system_id, target_component=status.component_id))

    def tell(self, system_id: int, decision: Decision) -> None:
        """The decision in STATUSTEXT for the operator, on the link the vehicle's autopilot is
        heard on (its ground stations are on that side; not repeated)."""
        for text in operator_messages(decision):
            self.router.send_to_autopilot(system_id, statustext_msg(text))

    def revise(self, system_id: int, request_id: int, *, now_s: float, **changes: object) -> bool:
        """The booked request's status with ``changes``, booked and sent, if it is still the
        latest; no new log line or history entry (the state stays). Whether it was."""
        current = self.book.get(system_id)
        if current is None or current.request_id != request_id:
            return False
        revised = replace(current, **changes)  # type: ignore[arg-type]
        self.book.set(revised, now_s=now_s)
        self.resend(revised)
        return True

    def advance(self, system_id: int, request_id: int, *, now_s: float, **changes: object) -> bool:
        """Move a booked request on (planning, uploaded, no_plan), if it is still the latest;
        whether it was."""
        current = self.book.get(system_id)
        if current is None or current.request_id != request_id:
            return False
        self.send(replace(current, **changes), now_s=now_s)  # type: ignore[arg-type]
        return True
