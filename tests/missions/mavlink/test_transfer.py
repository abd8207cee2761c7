"""Transfer outcomes: what callers can read from them."""

from __future__ import annotations

import pytest

from missions.mavlink.transfer import Failed, FailureReason, MissionTransferError, Stage, Succeeded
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
