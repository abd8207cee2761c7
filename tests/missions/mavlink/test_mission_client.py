"""The client machines against a scripted vehicle (a Probe) rather than the real server."""

from __future__ import annotations


import pytest

from missions.errors import MissionsError
from missions.items import ItemRow
from missions.mavlink import codec
from missions.mavlink.mission_client import ClearClient, DownloadClient, UploadClient
from missions.mavlink.rtt import RttEstimate
from missions.mavlink.transfer import (
    Failed,
    FailureReason,
    MissionResult,
    MissionTransferError,
    ProtocolTimeouts,
    Stage,
    Succeeded,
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
        (
            lambda t: UploadClient(
                make_rows(3),
                target_system=1,
                target_component=1,
                timeouts=t,
                source_system=GCS[0],
                source_component=GCS[1],
            ),
            "MISSION_COUNT",
        ),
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
def test_silent_vehicle_times_out_at_the_overall_time(make: object, first_kind: str) -> None:
    """With no answer each operation resends after the initial timeout, doubling each wait up to
    max_rto_s (1, 2, 3, 3 s), and fails TIMEOUT once transfer_timeout_s is spent."""
    timeouts = ProtocolTimeouts(transfer_timeout_s=10.0)
    client = make(timeouts)  # type: ignore[operator]
    bus, probe = rig(client)
    bus.run(until_s=30.0, step_s=0.01, stop=lambda: client.done)
    assert isinstance(client.result, Failed) and client.result.reason is FailureReason.TIMEOUT
    sent_at = [round(s.now_s, 2) for s in bus.sent(first_kind, sender="gcs")]
    assert sent_at == [0.0, 1.0, 3.0, 6.0, 9.0]
    assert bus.now_s == pytest.approx(10.0, abs=0.011)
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


def test_transfer_timeout_must_be_positive() -> None:
    """A zero overall time is refused, naming the field."""
    with pytest.raises(ValueError, match="transfer_timeout_s"):
        ProtocolTimeouts(transfer_timeout_s=0.0)


def test_a_stale_request_before_the_first_item_is_answered_with_the_count() -> None:
    """A request for seq 2 before any item was sent belongs to an abandoned upload: resend COUNT."""
    client = uploader(make_rows(3))
    bus, probe = rig(client)
    bus.send("vehicle", [codec.mavlink.MAVLink_mission_request_int_message(*GCS, 2, 0)])
    assert probe.of("MISSION_ITEM_INT") == []
    assert len(probe.of("MISSION_COUNT")) >= 1


def measured_uploader(rows: list[ItemRow], round_trip_s: float) -> UploadClient:
    return UploadClient(
        rows, target_system=1, target_component=1, source_system=GCS[0],
        source_component=GCS[1], rtt=RttEstimate().sampled(round_trip_s),
    )


def test_before_any_measurement_an_upload_measures_nothing() -> None:
    """COUNT at 0 s, request 0 at 0.3 s on a fresh link: it may be the vehicle's re-request
    after a lost first one, and nothing bounds it yet, so nothing is measured."""
    client = uploader(make_rows(3))
    bus, _ = rig(client)
    bus.now_s = 0.3
    bus.send("vehicle", [codec.request_int(0, 0, **TO_GCS)])
    assert client.rtt.samples == 0


def test_a_request_within_the_timeout_measures_the_round_trip() -> None:
    """Round trip known as 0.3 s: COUNT at 0 s, request 0 at 0.3 s is one more measurement."""
    client = measured_uploader(make_rows(3), 0.3)
    bus, _ = rig(client)
    bus.now_s = 0.3
    bus.send("vehicle", [codec.request_int(0, 0, **TO_GCS)])
    assert client.rtt.samples == 2 and client.rtt.srtt_s == pytest.approx(0.3)


def test_a_resent_count_gives_no_measurement() -> None:
    """COUNT resent at 1 s (initial timeout), request at 1.05 s: ambiguous, so no measurement
    (Karn); it came within the unbacked-off 1 s of the second copy, so the back-off ends."""
    client = uploader(make_rows(3))
    bus, _ = rig(client)
    bus.run(until_s=1.05, step_s=0.01)
    bus.send("vehicle", [codec.request_int(0, 0, **TO_GCS)])
    assert client.rtt.samples == 0 and client.rtt.backoffs == 0


def test_a_repeated_request_within_one_round_trip_is_not_answered() -> None:
    """Item 0 sent at 0.5 s; the vehicle's repeat at 0.7 s crossed it (round trip 0.5 s)."""
    client = measured_uploader(make_rows(3), 0.5)
    bus, probe = rig(client)
    bus.now_s = 0.5
    bus.send("vehicle", [codec.request_int(0, 0, **TO_GCS)])
    bus.now_s = 0.7
    bus.send("vehicle", [codec.request_int(0, 0, **TO_GCS)])
    assert len(probe.of("MISSION_ITEM_INT")) == 1 and client.frames_repeated == 0


def test_a_repeated_request_after_one_round_trip_is_answered_again() -> None:
    """Item 0 sent at 0.5 s; a repeat at 1.1 s means it was lost: it is sent again."""
    client = measured_uploader(make_rows(3), 0.5)
    bus, probe = rig(client)
    bus.now_s = 0.5
    bus.send("vehicle", [codec.request_int(0, 0, **TO_GCS)])
    bus.now_s = 1.1
    bus.send("vehicle", [codec.request_int(0, 0, **TO_GCS)])
    assert len(probe.of("MISSION_ITEM_INT")) == 2 and client.frames_repeated == 1


def test_an_upload_gives_up_at_the_callers_time() -> None:
    """give_up_at_s = 4 s with the vehicle silent: TIMEOUT at 4 s, not at transfer_timeout_s."""
    client = UploadClient(
        make_rows(3), target_system=1, target_component=1, source_system=GCS[0],
        source_component=GCS[1], give_up_at_s=4.0,
    )
    bus, _ = rig(client)
    bus.run(until_s=30.0, step_s=0.01, stop=lambda: client.done)
    assert isinstance(client.result, Failed) and client.result.reason is FailureReason.TIMEOUT
    assert bus.now_s == pytest.approx(4.0, abs=0.011)


def test_download_items_measure_the_round_trip() -> None:
    """REQUEST_LIST at 0 s, COUNT at 0.2 s, item 0 at 0.5 s: two measurements, 0.2 and 0.3 s."""
    client = DownloadClient(
        target_system=1, target_component=1, source_system=GCS[0], source_component=GCS[1]
    )
    bus, _ = rig(client)
    bus.now_s = 0.2
    bus.send("vehicle", [codec.count(2, 0, **TO_GCS)])
    bus.now_s = 0.5
    bus.send("vehicle", [codec.row_to_item_int(make_rows(2)[0], **TO_GCS)])
    assert client.rtt.samples == 2
    assert client.rtt.srtt_s == pytest.approx(0.875 * 0.2 + 0.125 * 0.3)


def test_the_fallback_resends_the_last_item_with_the_next_one() -> None:
    """Round trip 0.1 s (timeout 0.1 + 4 * 0.0375 = 0.25 s once the first request measured it
    again): item 0 at 0.1 s, no request for two timeouts -> item 0 again and item 1 with it at
    0.6 s, whichever the vehicle is waiting for."""
    client = measured_uploader(make_rows(3), 0.1)
    bus, probe = rig(client)
    bus.now_s = 0.1
    bus.send("vehicle", [codec.request_int(0, 0, **TO_GCS)])
    bus.run(until_s=0.75, step_s=0.01)
    sent = [(round(s.now_s, 2), s.fields["seq"]) for s in bus.sent("MISSION_ITEM_INT")]
    assert sent == [(0.1, 0), (0.6, 0), (0.6, 1)]
    assert (client.frames_sent, client.frames_repeated) == (4, 1)  # COUNT, 0, 0 again, 1


def test_a_request_crossing_the_item_sent_ahead_is_not_answered() -> None:
    """Item 1 went ahead at 0.6 s; the vehicle's request for it at 0.65 s, within one round
    trip, crossed it."""
    client = measured_uploader(make_rows(3), 0.1)
    bus, probe = rig(client)
    bus.now_s = 0.1
    bus.send("vehicle", [codec.request_int(0, 0, **TO_GCS)])
    bus.run(until_s=0.6, step_s=0.01)
    bus.now_s = 0.65
    bus.send("vehicle", [codec.request_int(1, 0, **TO_GCS)])
    assert [s.fields["seq"] for s in bus.sent("MISSION_ITEM_INT")] == [0, 0, 1]


def test_accepted_after_the_last_item_went_ahead_is_success() -> None:
    """The last item sent ahead of its request, then ACCEPTED: the upload succeeded."""
    client = measured_uploader(make_rows(2), 0.1)
    bus, _ = rig(client)
    bus.now_s = 0.1
    bus.send("vehicle", [codec.request_int(0, 0, **TO_GCS)])
    bus.run(until_s=0.7, step_s=0.01)
    bus.send("vehicle", [codec.ack(MissionResult.ACCEPTED, 0, **TO_GCS)])
    assert isinstance(client.result, Succeeded)


def test_a_request_later_than_the_timeout_measures_nothing() -> None:
    """Round trip 0.1 s: a request for item 1 only 0.4 s after item 0 went (past the 0.25 s
    timeout) may be the vehicle's re-request after a lost one, so SRTT stays."""
    client = measured_uploader(make_rows(3), 0.1)
    bus, _ = rig(client)
    bus.now_s = 0.1
    bus.send("vehicle", [codec.request_int(0, 0, **TO_GCS)])
    before = client.rtt
    bus.now_s = 0.5
    bus.send("vehicle", [codec.request_int(1, 0, **TO_GCS)])
    assert client.rtt.samples == before.samples and client.rtt.srtt_s == before.srtt_s


def test_an_answer_long_after_a_repeat_keeps_the_back_off() -> None:
    """Round trip 0.1 s; COUNT repeated after its timeout; the request 0.5 s after that copy,
    longer than the unbacked-off timeout, does not end the back-off: the timeout may be short."""
    client = measured_uploader(make_rows(3), 0.1)
    bus, _ = rig(client)
    bus.run(until_s=0.31, step_s=0.01)  # the 0.3 s timeout: COUNT again
    bus.now_s = 0.81
    bus.send("vehicle", [codec.request_int(0, 0, **TO_GCS)])
    assert client.rtt.backoffs == 1 and client.rtt.samples == 1


def test_an_unmeasured_upload_takes_the_shortest_of_three_delays_as_its_first_round_trip() -> None:
    """Fresh link: requests 0.3, 0.2 and 0.25 s after COUNT, item 0 and item 1 -> first SRTT
    0.2 s (a longer one may have been the vehicle's re-request), then the 0.25 s one counts as
    an ordinary measurement."""
    client = uploader(make_rows(4))
    bus, _ = rig(client)
    for seq, at_s in enumerate((0.3, 0.5, 0.75)):
        bus.now_s = at_s
        bus.send("vehicle", [codec.request_int(seq, 0, **TO_GCS)])
    assert client.rtt.samples == 2
    assert client.rtt.srtt_s == pytest.approx(0.875 * 0.2 + 0.125 * 0.25)
