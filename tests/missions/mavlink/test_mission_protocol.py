"""The client and server machines against each other over a lossy in-process bus."""

from __future__ import annotations

import struct
from collections.abc import Callable

import numpy as np

from missions.commands import MissionType
from missions.items import Flavour, ItemRow, rows_crc32
from missions.mavlink.identity import AGENT_COMPONENT_ID
from missions.mavlink.mission_client import (
    DEFAULT_TIMEOUTS,
    ClearClient,
    DownloadClient,
    UploadClient,
)
from missions.mavlink.mission_server import MissionServer, ServerConfig
from missions.mavlink.rtt import RttEstimate, RttSettings
from missions.mavlink.transfer import (
    Failed,
    FailureReason,
    MissionResult,
    ProtocolTimeouts,
    Stage,
    Succeeded,
)
from tests.missions.mavlink.conftest import GCS, VEHICLE, Recorder, make_rows
from tests.missions.mavlink.wire import Bus, drop_first, random_loss


def upload(
    bus: Bus,
    rows: list[ItemRow],
    *,
    name: str = "gcs",
    ids: tuple[int, int] = GCS,
    until_s: float = 30.0,
    mission_type: int = MissionType.MISSION,
    timeouts: ProtocolTimeouts = DEFAULT_TIMEOUTS,
    rtt: RttEstimate | None = None,
) -> UploadClient:
    client = UploadClient(
        rows,
        target_system=VEHICLE[0],
        target_component=VEHICLE[1],
        mission_type=mission_type,
        source_system=ids[0],
        source_component=ids[1],
        timeouts=timeouts,
        rtt=rtt,
    )
    if name not in bus.endpoints:
        bus.add(name, client, system=ids[0], component=ids[1])
    bus.attach(name, client)
    bus.send(name, client.start(bus.now_s))
    bus.run(until_s=bus.now_s + until_s, stop=lambda: client.done)
    return client


def download(
    bus: Bus, *, mission_type: int = MissionType.MISSION, until_s: float = 30.0
) -> DownloadClient:
    client = DownloadClient(
        target_system=VEHICLE[0],
        target_component=VEHICLE[1],
        mission_type=mission_type,
        source_system=1,
        source_component=AGENT_COMPONENT_ID,
    )
    if "agent" not in bus.endpoints:
        bus.add("agent", client, system=1, component=AGENT_COMPONENT_ID)
    bus.attach("agent", client)
    bus.send("agent", client.start(bus.now_s))
    bus.run(until_s=bus.now_s + until_s, stop=lambda: client.done)
    return client


def server_idle(server: MissionServer) -> Callable[[], bool]:
    return lambda: not server.busy


def same(a: list[ItemRow] | tuple[ItemRow, ...], b: list[ItemRow] | tuple[ItemRow, ...]) -> bool:
    return len(a) == len(b) and all(x.same_content(y) for x, y in zip(a, b, strict=True))


def test_complete_upload_replaces_the_mission(
    bus: Bus, server: MissionServer, new_rows: list[ItemRow], events: Recorder
) -> None:
    """A clean upload ends Succeeded, the vehicle stores the rows and raises one event."""
    client = upload(bus, new_rows)
    assert isinstance(client.result, Succeeded)
    assert same(server.stored(MissionType.MISSION), new_rows)
    assert [e.mission_type for e in events.events] == [MissionType.MISSION]
    assert (events.events[0].source_system, events.events[0].source_component) == GCS
    assert rows_crc32(client.result.rows, Flavour.PX4) == rows_crc32(new_rows, Flavour.PX4)
    assert not server.busy


def test_complete_download_returns_the_stored_rows(bus: Bus, old_rows: list[ItemRow]) -> None:
    """A download returns the vehicle's rows field for field and ACKs at the end."""
    client = download(bus)
    assert isinstance(client.result, Succeeded)
    assert same(client.result.rows, old_rows)
    assert bus.sent("MISSION_ACK", sender="agent", type=MissionResult.ACCEPTED)


def test_lost_item_is_requested_again(server: MissionServer, new_rows: list[ItemRow]) -> None:
    """When item 2 is lost the vehicle re-requests it on its own retry timer (the client's
    fallback, two timeouts of at least 0.5 s here, comes later) and the upload completes."""
    bus = Bus(drop=drop_first("MISSION_ITEM_INT", sender="gcs", seq=2))
    bus.add("vehicle", server, system=1, component=1)
    slow = ProtocolTimeouts(rtt=RttSettings(min_rto_s=0.5))
    client = upload(bus, new_rows, timeouts=slow)
    assert isinstance(client.result, Succeeded)
    again = bus.sent("MISSION_REQUEST_INT", sender="vehicle", seq=2)
    assert len(again) == 2
    assert again[1].now_s - again[0].now_s == server.config.timeouts.retry_s
    assert same(server.stored(), new_rows)


def test_lost_item_is_resent_by_the_client_when_its_fallback_comes_first(
    server: MissionServer, new_rows: list[ItemRow]
) -> None:
    """On a link this fast, once measured, the client's fallback (two retransmission timeouts
    at the 0.01 s granularity) resends the lost item before the vehicle's 0.25 s re-request,
    which never comes."""
    bus = Bus(drop=drop_first("MISSION_ITEM_INT", sender="gcs", seq=2))
    bus.add("vehicle", server, system=1, component=1)
    client = upload(bus, new_rows, rtt=RttEstimate().sampled(0.0))
    assert isinstance(client.result, Succeeded)
    assert len(bus.sent("MISSION_REQUEST_INT", sender="vehicle", seq=2)) == 1
    assert len(bus.sent("MISSION_ITEM_INT", sender="gcs", seq=2)) == 2
    assert client.frames_repeated == 1


def test_lost_final_ack_is_recovered(server: MissionServer, new_rows: list[ItemRow]) -> None:
    """A lost ACCEPTED: the client resends the last item, the vehicle ACKs it again."""
    bus = Bus(drop=drop_first("MISSION_ACK", sender="vehicle"))
    bus.add("vehicle", server, system=1, component=1)
    client = upload(bus, new_rows)
    assert isinstance(client.result, Succeeded)
    assert len(bus.sent("MISSION_ACK", sender="vehicle", type=MissionResult.ACCEPTED)) == 2
    assert same(server.stored(), new_rows)


def test_all_final_acks_lost_leaves_a_consistent_picture(
    server: MissionServer, new_rows: list[ItemRow]
) -> None:
    """If no ACK ever arrives the client says the outcome is unknown, and a download shows the
    vehicle holds the complete new mission (never a partial one)."""
    bus = Bus(drop=lambda src, msg: src == "vehicle" and msg.get_type() == "MISSION_ACK")
    bus.add("vehicle", server, system=1, component=1)
    client = upload(bus, new_rows, until_s=70.0)  # past the 60 s transfer_timeout_s
    assert isinstance(client.result, Failed)
    assert client.result.outcome_unknown
    bus.drop = lambda src, msg: False
    check = download(bus)
    assert check.result is not None and same(check.result.unwrap(), new_rows)


def test_lost_count_is_resent(server: MissionServer, new_rows: list[ItemRow]) -> None:
    """A lost MISSION_COUNT is resent after the initial retransmission timeout (nothing is
    measured yet) and the upload completes."""
    bus = Bus(drop=drop_first("MISSION_COUNT", sender="gcs"))
    bus.add("vehicle", server, system=1, component=1)
    client = upload(bus, new_rows)
    assert isinstance(client.result, Succeeded)
    counts = bus.sent("MISSION_COUNT", sender="gcs")
    initial_s = client.timeouts.rtt.initial_rto_s
    assert len(counts) == 2 and counts[1].now_s - counts[0].now_s >= initial_s


def test_abandoned_upload_keeps_the_old_mission(
    bus: Bus,
    server: MissionServer,
    old_rows: list[ItemRow],
    new_rows: list[ItemRow],
    events: Recorder,
) -> None:
    """A client that goes silent mid-way: the vehicle cancels, keeps the old mission, returns
    to idle, and takes a later upload."""
    quitter = UploadClient(
        new_rows, target_system=1, target_component=1, source_system=GCS[0], source_component=GCS[1]
    )
    bus.add("gcs", quitter, system=GCS[0], component=GCS[1])
    bus.drop = lambda src, msg: (
        src == "gcs" and msg.get_type() == "MISSION_ITEM_INT" and msg.seq >= 3
    )
    bus.send("gcs", quitter.start(bus.now_s))
    assert server.busy
    bus.attach("gcs", None)  # the client stops
    bus.run(until_s=bus.now_s + 5.0, stop=lambda: not server.busy)
    assert not server.busy
    assert same(server.stored(), old_rows) and events.events == []
    assert bus.sent("MISSION_ACK", sender="vehicle", type=MissionResult.OPERATION_CANCELLED)
    bus.drop = lambda src, msg: False
    later = upload(bus, make_rows(3))
    assert isinstance(later.result, Succeeded) and same(server.stored(), make_rows(3))


def test_new_count_restarts_the_upload(
    bus: Bus, server: MissionServer, new_rows: list[ItemRow]
) -> None:
    """A second MISSION_COUNT from the same client mid-way restarts with the new rows."""
    first = UploadClient(
        new_rows, target_system=1, target_component=1, source_system=GCS[0], source_component=GCS[1]
    )
    bus.add("gcs", first, system=GCS[0], component=GCS[1])
    bus.drop = lambda src, msg: (
        src == "gcs" and msg.get_type() == "MISSION_ITEM_INT" and msg.seq >= 2
    )
    bus.send("gcs", first.start(0.0))
    assert server.busy
    bus.drop = lambda src, msg: False
    second_rows = make_rows(5, lat0_deg=46.0)
    second = upload(bus, second_rows)
    assert isinstance(second.result, Succeeded)
    assert same(server.stored(), second_rows)


def _nan32(bits: int) -> float:
    return struct.unpack("<f", struct.pack("<I", bits))[0]


def _bits32(value: float) -> int:
    return struct.unpack("<I", struct.pack("<f", value))[0]


def test_nan_params_survive_upload_and_download_bit_for_bit(
    bus: Bus, server: MissionServer
) -> None:
    """Quiet NaN, negative NaN and a NaN with payload keep their float32 bits both ways."""
    nans = (0x7FC00000, 0xFFC00000, 0x7FC00123)
    base = make_rows(3)
    rows = [
        ItemRow(
            seq=r.seq,
            frame=r.frame,
            command=r.command,
            current=r.current,
            autocontinue=r.autocontinue,
            param1=r.param1,
            param2=_nan32(nans[0]),
            param3=_nan32(nans[1]),
            param4=_nan32(nans[2]),
            x=r.x,
            y=r.y,
            z=_nan32(nans[r.seq % 3]),
            mission_type=r.mission_type,
        )
        for r in base
    ]
    assert isinstance(upload(bus, rows).result, Succeeded)
    back = download(bus).result
    assert back is not None
    for sent, stored, got in zip(rows, server.stored(), back.unwrap(), strict=True):
        for name in ("param2", "param3", "param4", "z"):
            assert (
                _bits32(getattr(sent, name))
                == _bits32(getattr(stored, name))
                == _bits32(getattr(got, name))
            )
    assert rows_crc32(back.unwrap(), Flavour.PX4) == rows_crc32(rows, Flavour.PX4)


def test_busy_vehicle_denies_a_second_uploader(
    bus: Bus, server: MissionServer, new_rows: list[ItemRow]
) -> None:
    """While one client uploads, another client's COUNT gets ACK DENIED; the first completes."""
    first = UploadClient(
        new_rows, target_system=1, target_component=1, source_system=GCS[0], source_component=GCS[1]
    )
    bus.add("gcs", first, system=GCS[0], component=GCS[1])
    bus.drop = drop_first("MISSION_ITEM_INT", sender="gcs", seq=2)
    bus.send("gcs", first.start(0.0))
    intruder = upload(bus, make_rows(2), name="other", ids=(250, 190), until_s=0.01)
    assert isinstance(intruder.result, Failed)
    assert intruder.result.ack_code == MissionResult.DENIED
    bus.run(until_s=10.0, stop=lambda: first.done)
    assert isinstance(first.result, Succeeded) and same(server.stored(), new_rows)


def test_a_px4_flavoured_vehicle_refuses_a_second_uploader_with_error(
    new_rows: list[ItemRow],
) -> None:
    """PX4 answers a COUNT from another client during an upload MAV_MISSION_ERROR ("Busy")."""
    px4 = MissionServer(ServerConfig.for_flavour(Flavour.PX4, system_id=VEHICLE[0],
                                                 component_id=VEHICLE[1]))
    bus = Bus()
    bus.add("vehicle", px4, system=VEHICLE[0], component=VEHICLE[1])
    first = UploadClient(
        new_rows, target_system=1, target_component=1, source_system=GCS[0], source_component=GCS[1]
    )
    bus.add("gcs", first, system=GCS[0], component=GCS[1])
    bus.drop = drop_first("MISSION_ITEM_INT", sender="gcs", seq=2)
    bus.send("gcs", first.start(0.0))
    intruder = upload(bus, make_rows(2), name="other", ids=(250, 190), until_s=0.01)
    assert isinstance(intruder.result, Failed) and intruder.result.refused_for_now
    assert intruder.result.ack_code == MissionResult.ERROR


def test_mission_types_are_stored_apart(
    bus: Bus, server: MissionServer, old_rows: list[ItemRow]
) -> None:
    """A fence upload leaves the mission alone, and a fence download returns the fence."""
    fence = [
        ItemRow(
            seq=i,
            frame=5,
            command=5001,
            current=0,
            autocontinue=1,
            param1=4.0,
            param2=0.0,
            param3=0.0,
            param4=0.0,
            x=473970000 + i,
            y=85450000,
            z=0.0,
            mission_type=MissionType.FENCE,
        )
        for i in range(4)
    ]
    assert isinstance(upload(bus, fence, mission_type=MissionType.FENCE).result, Succeeded)
    assert same(server.stored(MissionType.MISSION), old_rows)
    got = download(bus, mission_type=MissionType.FENCE).result
    assert got is not None and same(got.unwrap(), fence)


def test_empty_upload_clears(bus: Bus, server: MissionServer, events: Recorder) -> None:
    """MISSION_COUNT 0 is a clear: ACCEPTED at once, nothing stored, one event."""
    client = upload(bus, [])
    assert isinstance(client.result, Succeeded)
    assert server.stored() == () and len(events.events) == 1


def test_clear_all_clears_every_type(bus: Bus, server: MissionServer, events: Recorder) -> None:
    """MISSION_CLEAR_ALL with type ALL empties mission, fence and rally."""
    client = ClearClient(
        target_system=1,
        target_component=1,
        mission_type=255,
        source_system=GCS[0],
        source_component=GCS[1],
    )
    bus.add("gcs", client, system=GCS[0], component=GCS[1])
    bus.send("gcs", client.start(0.0))
    assert isinstance(client.result, Succeeded)
    assert all(server.stored(t) == () for t in (0, 1, 2))
    assert sorted(e.mission_type for e in events.events) == [0, 1, 2]


def test_lost_clear_ack_is_retried(server: MissionServer) -> None:
    """A lost ACK to MISSION_CLEAR_ALL: the clear is sent again and then succeeds."""
    bus = Bus(drop=drop_first("MISSION_ACK", sender="vehicle"))
    bus.add("vehicle", server, system=1, component=1)
    client = ClearClient(
        target_system=1, target_component=1, source_system=GCS[0], source_component=GCS[1]
    )
    bus.add("gcs", client, system=GCS[0], component=GCS[1])
    bus.send("gcs", client.start(0.0))
    bus.run(until_s=10.0, stop=lambda: client.done)
    assert isinstance(client.result, Succeeded) and server.stored() == ()
    assert len(bus.sent("MISSION_CLEAR_ALL", sender="gcs")) == 2


def test_download_recovers_a_lost_item(server: MissionServer, old_rows: list[ItemRow]) -> None:
    """A lost MISSION_ITEM_INT in a download is requested again by the client."""
    bus = Bus(drop=drop_first("MISSION_ITEM_INT", sender="vehicle", seq=1))
    bus.add("vehicle", server, system=1, component=1)
    client = download(bus)
    assert client.result is not None and same(client.result.unwrap(), old_rows)
    assert len(bus.sent("MISSION_REQUEST_INT", sender="agent", seq=1)) == 2


def test_cancel_mid_upload_keeps_the_old_mission(
    bus: Bus, server: MissionServer, old_rows: list[ItemRow], new_rows: list[ItemRow]
) -> None:
    """cancel() tells the vehicle, which drops the upload at once and keeps the old rows."""
    client = UploadClient(
        new_rows, target_system=1, target_component=1, source_system=GCS[0], source_component=GCS[1]
    )
    bus.add("gcs", client, system=GCS[0], component=GCS[1])
    bus.drop = lambda src, msg: (
        src == "gcs" and msg.get_type() == "MISSION_ITEM_INT" and msg.seq >= 2
    )
    bus.send("gcs", client.start(0.0))
    bus.send("gcs", client.cancel(0.1))
    assert not server.busy and same(server.stored(), old_rows)
    assert isinstance(client.result, Failed) and client.result.reason is FailureReason.CANCELLED


def test_random_loss_never_leaves_a_partial_mission(
    old_rows: list[ItemRow], new_rows: list[ItemRow]
) -> None:
    """Under 20-70 % random loss the vehicle holds the old or the whole new mission, and it holds
    the new one whenever the client reports success (and the old one when the client failed
    before sending the last item)."""
    outcomes = set()
    for seed in range(60):
        rng = np.random.default_rng(seed)
        loss = (0.2, 0.45, 0.7)[seed % 3]
        server = MissionServer()
        server.load(MissionType.MISSION, old_rows)
        bus = Bus(drop=random_loss(rng, loss))
        bus.add("vehicle", server, system=1, component=1)
        client = upload(bus, new_rows, until_s=60.0)
        stored = server.stored()
        assert same(stored, old_rows) or same(stored, new_rows)
        result = client.result
        assert result is not None
        if isinstance(result, Succeeded):
            assert same(stored, new_rows)
        elif result.stage is not Stage.ACK:
            assert same(stored, old_rows)
        outcomes.add(type(result).__name__)
        bus.run(until_s=bus.now_s + 5.0, stop=server_idle(server))
        assert not server.busy
    assert outcomes == {"Succeeded", "Failed"}
