"""What the mission-protocol machines share: timeouts, ACK codes and transfer outcomes."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum, StrEnum

from missions.items import ItemRow
from missions.mavlink.rtt import RttSettings


class MissionResult(IntEnum):
    """MAV_MISSION_RESULT (common.xml), the ``type`` of MISSION_ACK."""

    ACCEPTED = 0
    ERROR = 1
    UNSUPPORTED_FRAME = 2
    UNSUPPORTED = 3
    NO_SPACE = 4
    INVALID = 5
    INVALID_SEQUENCE = 13
    DENIED = 14
    OPERATION_CANCELLED = 15


@dataclass(frozen=True, slots=True, kw_only=True)
class ProtocolTimeouts:
    """How the mission-protocol clients wait and when they give up.

    Each wait is the link's retransmission timeout (``missions.mavlink.rtt``), measured from
    the round trips of the transfer itself and backed off on every timeout, within the bounds of
    ``rtt``. Retries have no count: a transfer gives up when its overall time runs out, the
    caller's deadline or else ``transfer_timeout_s`` from its start.
    """

    rtt: RttSettings = field(default_factory=RttSettings)
    transfer_timeout_s: float = 60.0

    def __post_init__(self) -> None:
        value = self.transfer_timeout_s
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"ProtocolTimeouts.transfer_timeout_s: must be > 0 (got {value!r})")


class FailureReason(StrEnum):
    TIMEOUT = "timeout"
    ACK_ERROR = "ack_error"  # the other side sent MISSION_ACK with an error code
    PROTOCOL_ERROR = "protocol_error"  # the other side broke the sequence
    CANCELLED = "cancelled"  # we gave up on our own (cancel())


class Stage(StrEnum):
    """Where a transfer was when it ended."""

    COUNT = "count"  # upload: waiting for the first request
    ITEMS = "items"
    ACK = "ack"  # upload: every item sent, waiting for the final ACK
    REQUEST_LIST = "request_list"  # download: waiting for MISSION_COUNT
    CLEAR = "clear"


# Refusals that mean "not now": while another client's transfer is in progress PX4 answers
# MAV_MISSION_ERROR and ArduPilot MAV_MISSION_DENIED; a cancelled transfer may be started again.
REFUSED_FOR_NOW = frozenset({MissionResult.ERROR, MissionResult.DENIED,
                             MissionResult.OPERATION_CANCELLED})
# The first pause before asking again after such a refusal; it doubles up to the last.
REFUSAL_BACKOFF_S = (0.5, 1.0, 2.0)


def refusal_backoff_s(refusals: int) -> float:
    """The pause before the next attempt after ``refusals`` (>= 1) refusals in a row."""
    return REFUSAL_BACKOFF_S[min(refusals, len(REFUSAL_BACKOFF_S)) - 1]


class MissionTransferError(RuntimeError):
    """A mission upload, download or clear failed; ``failure`` says how."""

    def __init__(self, failure: Failed) -> None:
        self.failure = failure
        super().__init__(failure.describe())


@dataclass(frozen=True, slots=True, kw_only=True)
class Succeeded:
    """A finished transfer: the rows uploaded or downloaded (empty for a clear)."""

    rows: tuple[ItemRow, ...] = ()

    @property
    def count(self) -> int:
        return len(self.rows)

    def unwrap(self) -> tuple[ItemRow, ...]:
        return self.rows


@dataclass(frozen=True, slots=True, kw_only=True)
class Failed:
    """A transfer that did not complete.

    ``ack_code`` is the MAV_MISSION_RESULT of the other side's ACK (ACK_ERROR only, else -1).
    An upload that fails at Stage.ACK by TIMEOUT sent every item: the vehicle may hold the new
    mission, so a caller that must know downloads it and compares CRC32.
    """

    reason: FailureReason
    stage: Stage
    detail: str
    ack_code: int = -1

    @property
    def outcome_unknown(self) -> bool:
        return self.reason is FailureReason.TIMEOUT and self.stage is Stage.ACK

    @property
    def refused_for_now(self) -> bool:
        """The other side refused with an ACK that a later attempt may get past (it is busy
        with another client's transfer); other refusals (no space, an invalid item) stand."""
        return self.reason is FailureReason.ACK_ERROR and self.ack_code in REFUSED_FOR_NOW

    def describe(self) -> str:
        code = ""
        if self.ack_code >= 0:
            try:
                code = f" (MAV_MISSION_{MissionResult(self.ack_code).name})"
            except ValueError:
                code = f" (MAV_MISSION_RESULT {self.ack_code})"
        return f"mission transfer {self.reason} at {self.stage}{code}: {self.detail}"

    def unwrap(self) -> tuple[ItemRow, ...]:
        raise MissionTransferError(self)


TransferResult = Succeeded | Failed
