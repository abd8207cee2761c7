"""COMMAND_LONG and its COMMAND_ACK as a pure state machine: send, wait, send again, settle.

Each attempt waits ``ack_timeout_s`` for a COMMAND_ACK of this command from the target system;
a repeat carries ``confirmation`` counted up, as the MAVLink command protocol asks. IN_PROGRESS
keeps the wait open (``ack_timeout_s`` again from then); ACCEPTED ends it; any other result ends
it at once (a DENIED mode change does not improve by asking again). After ``attempts`` waits
without an answer it gives up. The GCS (``gcs start``) and the agent (mode changes) run it with
``missions.mavlink.driver.drive``, like the mission-protocol machines.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum

from missions.mavlink import uav_replan_dialect as d
from missions.mavlink.codec import Message, Received

PARAMS = 7


class MavResult(IntEnum):
    """MAV_RESULT (common.xml), the ``result`` of COMMAND_ACK."""

    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4
    IN_PROGRESS = 5
    CANCELLED = 6


@dataclass(frozen=True, slots=True, kw_only=True)
class CommandTimeouts:
    """How long each attempt waits for its COMMAND_ACK, and how many attempts there are."""

    ack_timeout_s: float = 0.5
    attempts: int = 3

    def __post_init__(self) -> None:
        if not (math.isfinite(self.ack_timeout_s) and self.ack_timeout_s > 0.0):
            raise ValueError(f"CommandTimeouts.ack_timeout_s: must be > 0 "
                             f"(got {self.ack_timeout_s!r})")
        if self.attempts < 1:
            raise ValueError(f"CommandTimeouts.attempts: must be >= 1 (got {self.attempts!r})")


@dataclass(frozen=True, slots=True, kw_only=True)
class CommandOutcome:
    """How a command ended: ``result`` is the MAV_RESULT of the ACK that settled it, None when
    no ACK came in ``attempts`` attempts."""

    command: int
    result: int | None
    attempts: int

    @property
    def accepted(self) -> bool:
        return self.result == MavResult.ACCEPTED

    @property
    def result_name(self) -> str:
        """The result in lower case (``denied``), or its number if MAV_RESULT has no such one."""
        if self.result is None:
            return "no answer"
        try:
            return MavResult(self.result).name.lower()
        except ValueError:
            return str(self.result)


class CommandClient:
    """One command to one component; feed it every COMMAND_ACK (others' are ignored)."""

    def __init__(self, command: int, params: Sequence[float], *, target_system: int,
                 target_component: int, timeouts: CommandTimeouts = CommandTimeouts()) -> None:
        if len(params) > PARAMS:
            raise ValueError(f"command {command}: {len(params)} params, COMMAND_LONG has "
                             f"{PARAMS}")
        self.command = int(command)
        self.params = tuple(float(p) for p in params) + (0.0,) * (PARAMS - len(params))
        self.target_system = target_system
        self.target_component = target_component
        self.timeouts = timeouts
        self.attempts = 0
        self._deadline_s: float | None = None
        self._result: CommandOutcome | None = None

    @property
    def done(self) -> bool:
        return self._result is not None

    @property
    def result(self) -> CommandOutcome | None:
        """None while waiting; then how it ended."""
        return self._result

    @property
    def next_deadline_s(self) -> float | None:
        return None if self.done else self._deadline_s

    def start(self, now_s: float) -> list[Message]:
        return [self._send(now_s)]

    def on_message(self, msg: Received, now_s: float) -> list[Message]:
        if (self.done or msg.get_type() != "COMMAND_ACK" or int(msg.command) != self.command
                or msg.get_srcSystem() != self.target_system):
            return []
        result = int(msg.result)
        if result == MavResult.IN_PROGRESS:
            self._deadline_s = now_s + self.timeouts.ack_timeout_s
            return []
        self._result = CommandOutcome(command=self.command, result=result, attempts=self.attempts)
        return []

    def on_tick(self, now_s: float) -> list[Message]:
        if self.done or self._deadline_s is None or now_s < self._deadline_s:
            return []
        if self.attempts >= self.timeouts.attempts:
            self._result = CommandOutcome(command=self.command, result=None,
                                          attempts=self.attempts)
            return []
        return [self._send(now_s)]

    def _send(self, now_s: float) -> Message:
        confirmation = self.attempts
        self.attempts += 1
        self._deadline_s = now_s + self.timeouts.ack_timeout_s
        return d.MAVLink_command_long_message(self.target_system, self.target_component,
                                              self.command, confirmation, *self.params)
