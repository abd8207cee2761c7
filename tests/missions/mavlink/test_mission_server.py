"""The vehicle-side machine poked by hand: legacy requests, validation, addressing."""

from __future__ import annotations

import pytest

from missions.commands import MissionType
from missions.errors import MissionsError
from missions.items import Flavour, ItemRow
from missions.mavlink import codec
from missions.mavlink.mission_server import MissionServer, ServerConfig
from missions.mavlink.transfer import MissionResult
from tests.missions.mavlink.conftest import GCS, make_rows
from tests.missions.mavlink.wire import Bus, Probe


def poke(server: MissionServer, msg: codec.Message) -> Probe:
    bus = Bus()
    bus.add("vehicle", server, system=1, component=1)
    probe = Probe()
    bus.add("probe", probe, system=GCS[0], component=GCS[1])
    bus.send("probe", [msg])
    return probe


def to_vehicle() -> dict[str, int]:
    return {"target_system": 1, "target_component": 1}


def legacy_request(seq: int) -> codec.Message:
    return codec.mavlink.MAVLink_mission_request_message(1, 1, seq, 0)


def test_ardupilot_flavour_answers_mission_request_with_mission_item(
    old_rows: list[ItemRow],
) -> None:
    """ArduPilot style: MISSION_REQUEST gets the float MISSION_ITEM, lat/lon in degrees."""
    server = MissionServer(ServerConfig.for_flavour(Flavour.ARDUPILOT))
    server.load(MissionType.MISSION, old_rows)
    probe = poke(server, legacy_request(0))
    (item,) = probe.of("MISSION_ITEM")
    assert item.seq == 0 and item.x == pytest.approx(old_rows[0].x / 1e7, abs=1e-5)


def test_px4_flavour_refuses_mission_request(old_rows: list[ItemRow]) -> None:
    """PX4 style: MISSION_REQUEST is answered with ACK UNSUPPORTED and no item."""
    server = MissionServer(ServerConfig.for_flavour(Flavour.PX4))
    server.load(MissionType.MISSION, old_rows)
    probe = poke(server, legacy_request(0))
    assert [m.type for m in probe.of("MISSION_ACK")] == [MissionResult.UNSUPPORTED]
    assert probe.of("MISSION_ITEM") == [] and probe.of("MISSION_ITEM_INT") == []


def test_request_beyond_the_mission_gets_invalid_sequence(server: MissionServer) -> None:
    """MISSION_REQUEST_INT for a seq past the end is refused with INVALID_SEQUENCE."""
    probe = poke(server, codec.request_int(99, 0, **to_vehicle()))
    assert [m.type for m in probe.of("MISSION_ACK")] == [MissionResult.INVALID_SEQUENCE]


@pytest.mark.parametrize("kind", ["count", "request_list"])
def test_unknown_mission_type_is_unsupported(server: MissionServer, kind: str) -> None:
    """MISSION_COUNT or REQUEST_LIST for a type other than mission/fence/rally is refused."""
    msg = (
        codec.count(3, 7, **to_vehicle())
        if kind == "count"
        else codec.request_list(7, **to_vehicle())
    )
    probe = poke(server, msg)
    assert [m.type for m in probe.of("MISSION_ACK")] == [MissionResult.UNSUPPORTED]
    assert not server.busy


def test_too_many_items_is_no_space() -> None:
    """A COUNT above max_items is refused with NO_SPACE and no upload starts."""
    server = MissionServer(ServerConfig(max_items=10))
    probe = poke(server, codec.count(11, 0, **to_vehicle()))
    assert [m.type for m in probe.of("MISSION_ACK")] == [MissionResult.NO_SPACE]
    assert not server.busy


def test_messages_for_another_vehicle_are_ignored(server: MissionServer) -> None:
    """A MISSION_COUNT addressed to system 2 leaves system 1 idle and silent."""
    probe = poke(server, codec.count(3, 0, target_system=2, target_component=1))
    assert probe.inbox == [] and not server.busy


def test_download_reports_count_of_the_stored_type(
    server: MissionServer, old_rows: list[ItemRow]
) -> None:
    """REQUEST_LIST is answered with the stored count of that mission type, addressed back."""
    probe = poke(server, codec.request_list(0, **to_vehicle()))
    (reply,) = probe.of("MISSION_COUNT")
    assert reply.count == len(old_rows)
    assert (reply.target_system, reply.target_component) == GCS


def test_upload_requests_item_zero_first(server: MissionServer) -> None:
    """After MISSION_COUNT the vehicle asks for seq 0 with MISSION_REQUEST_INT."""
    probe = poke(server, codec.count(3, 0, **to_vehicle()))
    assert [(m.seq, m.mission_type) for m in probe.of("MISSION_REQUEST_INT")] == [(0, 0)]
    assert server.busy


def test_silence_after_count_is_re_requested_every_retry_period(server: MissionServer) -> None:
    """Silence after COUNT: the item is requested again every 0.25 s (PX4's retry timeout)."""
    bus = Bus()
    bus.add("vehicle", server, system=1, component=1)
    probe = Probe()
    bus.add("probe", probe, system=GCS[0], component=GCS[1])
    bus.send("probe", [codec.count(3, 0, **to_vehicle())])
    bus.run(until_s=1.0, step_s=0.01)
    sent_at = [round(s.now_s, 2) for s in bus.sent("MISSION_REQUEST_INT", sender="vehicle")]
    assert sent_at == [0.0, 0.25, 0.5, 0.75, 1.0]


def test_abandon_happens_after_the_protocol_timeout(server: MissionServer) -> None:
    """Nothing from the uploader for 5 s (PX4's protocol timeout): ACK OPERATION_CANCELLED."""
    bus = Bus()
    bus.add("vehicle", server, system=1, component=1)
    probe = Probe()
    bus.add("probe", probe, system=GCS[0], component=GCS[1])
    bus.send("probe", [codec.count(3, 0, **to_vehicle())])
    bus.run(until_s=10.0, step_s=0.01, stop=lambda: not server.busy)
    assert [m.type for m in probe.of("MISSION_ACK")] == [MissionResult.OPERATION_CANCELLED]
    assert bus.now_s == pytest.approx(server.config.timeouts.protocol_s, abs=0.011)


def test_an_item_restarts_the_protocol_timeout(server: MissionServer) -> None:
    """An item 4 s into the upload keeps it alive past 5 s from its start."""
    bus = Bus()
    bus.add("vehicle", server, system=1, component=1)
    probe = Probe()
    bus.add("probe", probe, system=GCS[0], component=GCS[1])
    bus.send("probe", [codec.count(3, 0, **to_vehicle())])
    bus.run(until_s=4.0, step_s=0.01)
    bus.send("probe", [codec.row_to_item_int(make_rows(3)[0], **to_vehicle())])
    bus.run(until_s=8.5, step_s=0.01)
    assert server.busy
    bus.run(until_s=9.5, step_s=0.01, stop=lambda: not server.busy)
    assert not server.busy and bus.now_s == pytest.approx(9.0, abs=0.011)


def test_config_refuses_bad_ids() -> None:
    """A system id outside 1..255 is refused, naming the field and the value."""
    with pytest.raises(MissionsError, match=r"system_id.*0"):
        ServerConfig(system_id=0)


def test_load_refuses_mission_type_all(server: MissionServer) -> None:
    """Rows are stored per concrete type; ALL (255) is not one."""
    with pytest.raises(MissionsError, match="mission_type"):
        server.load(255, [])
