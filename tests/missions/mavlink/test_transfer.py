"""Transfer outcomes: what callers can read from them."""

from __future__ import annotations

import pytest

from missions.mavlink.transfer import (
    Failed,
    FailureReason,
    MissionResult,
    MissionTransferError,
    Stage,
    Succeeded,
    refusal_backoff_s,
)
from tests.missions.mavlink.conftest import make_rows


def test_succeeded_unwraps_to_its_rows() -> None:
    """Succeeded gives its rows back and counts them."""
    rows = make_rows(3)
    done = Succeeded(rows=tuple(rows))
    assert done.unwrap() == tuple(rows) and done.count == 3


def test_failed_unwrap_raises_with_reason_stage_and_code() -> None:
    """Failed.unwrap raises MissionTransferError whose message names reason, stage and code."""
    failed = Failed(reason=FailureReason.ACK_ERROR, stage=Stage.ITEMS, detail="x", ack_code=15)
    with pytest.raises(
        MissionTransferError, match=r"ack_error at items \(MAV_MISSION_OPERATION_CANCELLED\)"
    ):
        failed.unwrap()


@pytest.mark.parametrize(
    ("reason", "stage", "unknown"),
    [
        (FailureReason.TIMEOUT, Stage.ACK, True),
        (FailureReason.TIMEOUT, Stage.ITEMS, False),
        (FailureReason.ACK_ERROR, Stage.ACK, False),
    ],
)
def test_outcome_unknown_only_when_the_final_ack_never_came(
    reason: FailureReason, stage: Stage, unknown: bool
) -> None:
    """Only a timeout after the last item leaves the vehicle's state in doubt."""
    assert Failed(reason=reason, stage=stage, detail="").outcome_unknown is unknown


@pytest.mark.parametrize(
    ("code", "for_now"),
    [
        (MissionResult.ERROR, True),  # PX4, busy with another client
        (MissionResult.DENIED, True),  # ArduPilot, busy with another client
        (MissionResult.OPERATION_CANCELLED, True),
        (MissionResult.NO_SPACE, False),
        (MissionResult.INVALID, False),
        (MissionResult.UNSUPPORTED_FRAME, False),
    ],
)
def test_only_refusals_that_mean_not_now_are_worth_another_attempt(
    code: MissionResult, for_now: bool
) -> None:
    """A busy vehicle's answers may change; a refusal of the mission itself stands."""
    failed = Failed(reason=FailureReason.ACK_ERROR, stage=Stage.COUNT, detail="x", ack_code=code)
    assert failed.refused_for_now is for_now


def test_a_timeout_is_not_a_refusal() -> None:
    """No ACK at all is handled by the retransmission timers, not as a refusal."""
    failed = Failed(reason=FailureReason.TIMEOUT, stage=Stage.COUNT, detail="x")
    assert not failed.refused_for_now


def test_the_pause_after_refusals_doubles_to_its_cap() -> None:
    """0.5 s, 1 s, then 2 s for every further refusal in a row."""
    assert [refusal_backoff_s(n) for n in range(1, 6)] == [0.5, 1.0, 2.0, 2.0, 2.0]
