"""The client machines against a scripted vehicle (a Probe) rather than the real server."""

from __future__ import annotations

from typing import Any

import pytest

from missions.errors import MissionsError
from missions.items import ItemRow
from missions.mavlink import codec
from missions.mavlink.mission_client import ClearClient, DownloadClient, UploadClient
from missions.mavlink.transfer import (
    Failed,
    FailureReason,
    MissionResult,
    MissionTransferError,
    ProtocolTimeouts,
    Stage,
)
from tests.missions.mavlink.conftest import GCS, make_rows
from tests.missions.mavlink.wire import Bus, Probe

TO_GCS = {"target_system": GCS[0], "target_component": GCS[1]}


def rig(
    client: UploadClient | DownloadClient | ClearClient, *, vehicle: tuple[int, int] = (1, 1)
) -> tuple[Bus, Probe]:
    bus = Bus()
    probe = Probe()
    bus.add("vehicle", probe, system=vehicle[0], component=vehicle[1])
    bus.add("gcs", client, system=GCS[0], component=GCS[1])
    bus.send("gcs", client.start(0.0))
    return bus, probe


def uploader(rows: list[ItemRow]) -> UploadClient:
    return UploadClient(
        rows, target_system=1, target_component=1, source_system=GCS[0], source_component=GCS[1]
    )


def test_legacy_mission_request_is_answered_with_item_int() -> None:
    """A vehicle that asks with the deprecated MISSION_REQUEST still gets MISSION_ITEM_INT."""
    rows = make_rows(3)
    client = uploader(rows)
    bus, probe = rig(client)
    bus.send("vehicle", [codec.mavlink.MAVLink_mission_request_message(*GCS, 0, 0)])
    (item,) = probe.of("MISSION_ITEM_INT")
    assert codec.item_int_to_row(item).same_content(rows[0])


def test_requests_from_another_system_are_ignored() -> None:
    """Only the target vehicle drives the upload: a request from system 2 gets nothing."""
    client = uploader(make_rows(3))
    bus = Bus()
    stranger = Probe()
    bus.add("stranger", stranger, system=2, component=1)
    bus.add("gcs", client, system=GCS[0], component=GCS[1])
    bus.send("gcs", client.start(0.0))
    bus.send("stranger", [codec.request_int(0, 0, **TO_GCS)])
    assert stranger.of("MISSION_ITEM_INT") == [] and not client.done


def test_request_past_the_end_is_a_protocol_error() -> None:
    """A request for seq >= count fails the upload and cancels it on the vehicle."""
    client = uploader(make_rows(3))
    bus, probe = rig(client)
    bus.send("vehicle", [codec.request_int(3, 0, **TO_GCS)])
    assert (
        isinstance(client.result, Failed) and client.result.reason is FailureReason.PROTOCOL_ERROR
    )
    assert [m.type for m in probe.of("MISSION_ACK")] == [MissionResult.OPERATION_CANCELLED]


def test_early_accepted_is_a_protocol_error() -> None:
    """ACK ACCEPTED before every item was sent is not success (as MAVSDK treats it)."""
    client = uploader(make_rows(3))
    bus, _ = rig(client)
    bus.send("vehicle", [codec.request_int(0, 0, **TO_GCS), codec.ack(0, 0, **TO_GCS)])
    assert (
        isinstance(client.result, Failed) and client.result.reason is FailureReason.PROTOCOL_ERROR
    )


def test_error_ack_carries_the_vehicle_code() -> None:
    """An error ACK ends the upload with ACK_ERROR and the vehicle's MAV_MISSION_RESULT."""
    client = uploader(make_rows(3))
    bus, _ = rig(client)
    bus.send("vehicle", [codec.ack(MissionResult.NO_SPACE, 0, **TO_GCS)])
    assert isinstance(client.result, Failed)
    assert (client.result.reason, client.result.ack_code, client.result.stage) == (
        FailureReason.ACK_ERROR,
        MissionResult.NO_SPACE,
        Stage.COUNT,
    )
    with pytest.raises(MissionTransferError, match="NO_SPACE"):
        client.result.unwrap()


def test_ack_for_another_mission_type_is_ignored() -> None:
    """An ACK about the fence does not end a mission upload."""
    client = uploader(make_rows(3))
    bus, _ = rig(client)
    bus.send("vehicle", [codec.ack(MissionResult.ERROR, 1, **TO_GCS)])
    assert not client.done


@pytest.mark.parametrize(
    ("make", "first_kind"),
    [
        (lambda t: uploader(make_rows(3)), "MISSION_COUNT"),
        (
            lambda t: DownloadClient(
                target_system=1,
                target_component=1,
                timeouts=t,
                source_system=GCS[0],
                source_component=GCS[1],
            ),
            "MISSION_REQUEST_LIST",
        ),
        (
            lambda t: ClearClient(
                target_system=1,
                target_component=1,
                timeouts=t,
                source_system=GCS[0],
                source_component=GCS[1],
            ),
            "MISSION_CLEAR_ALL",
        ),
    ],
)
def test_silent_vehicle_times_out_after_the_retries(make: object, first_kind: str) -> None:
    """With no answer each operation sends 1 + max_retries times, ack_timeout_s apart; fails."""
    timeouts = ProtocolTimeouts()
    client = make(timeouts)  # type: ignore[operator]
    bus, probe = rig(client)
    bus.run(until_s=30.0, step_s=0.01, stop=lambda: client.done)
    assert isinstance(client.result, Failed) and client.result.reason is FailureReason.TIMEOUT
    assert len(probe.of(first_kind)) == 1 + timeouts.max_retries
    assert bus.now_s == pytest.approx(
        (1 + timeouts.max_retries) * timeouts.ack_timeout_s, abs=0.011
    )
    assert client.next_deadline_s is None


def test_download_of_an_empty_mission_acks_and_returns_nothing() -> None:
    """COUNT 0 in a download: the client ACKs ACCEPTED and succeeds with no rows."""
    client = DownloadClient(
        target_system=1, target_component=1, source_system=GCS[0], source_component=GCS[1]
    )
    bus, probe = rig(client)
    bus.send("vehicle", [codec.count(0, 0, **TO_GCS)])
    assert client.result is not None and client.result.unwrap() == ()
    assert [m.type for m in probe.of("MISSION_ACK")] == [MissionResult.ACCEPTED]


def test_rows_must_be_numbered_from_zero() -> None:
    """Rows with a gap are refused, naming the row and its seq."""
    rows = make_rows(3)
    with pytest.raises(MissionsError, match=r"rows\[1\]\.seq.*2"):
        uploader([rows[0], rows[2]])


def test_rows_of_another_type_are_refused() -> None:
    """Mission rows cannot be uploaded as a fence."""
    with pytest.raises(MissionsError, match=r"rows\[0\]\.mission_type"):
        UploadClient(
            make_rows(2),
            target_system=1,
            target_component=1,
            mission_type=1,
            source_system=GCS[0],
            source_component=GCS[1],
        )


def test_mission_type_all_is_only_for_clear() -> None:
    """A download of type ALL (255) is refused; a clear of ALL is allowed."""
    with pytest.raises(MissionsError, match="mission_type"):
        DownloadClient(
            target_system=1,
            target_component=1,
            mission_type=255,
            source_system=GCS[0],
            source_component=GCS[1],
        )
    ClearClient(
        target_system=1,
        target_component=1,
        mission_type=255,
        source_system=GCS[0],
        source_component=GCS[1],
    )


@pytest.mark.parametrize("field", ["ack_timeout_s", "item_timeout_s"])
def test_timeouts_must_be_positive(field: str) -> None:
    """A zero wait is refused, naming the field."""
    with pytest.raises(ValueError, match=field):
        kwargs: dict[str, Any] = {field: 0.0}
        ProtocolTimeouts(**kwargs)


def test_a_stale_request_before_the_first_item_is_answered_with_the_count() -> None:
    """A request for seq 2 before any item was sent belongs to an abandoned upload: resend COUNT."""
    client = uploader(make_rows(3))
    bus, probe = rig(client)
    bus.send("vehicle", [codec.mavlink.MAVLink_mission_request_int_message(*GCS, 2, 0)])
    assert probe.of("MISSION_ITEM_INT") == []
    assert len(probe.of("MISSION_COUNT")) >= 1
