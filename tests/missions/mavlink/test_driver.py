"""The shared driver runs a mission-protocol machine over an inbox and a send function."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any

from missions.items import ItemRow
from missions.mavlink import uav_replan_dialect as d
from missions.mavlink.driver import drive
from missions.mavlink.mission_client import DownloadClient
from missions.mavlink.mission_server import MissionServer
from missions.mavlink.rtt import RttSettings
from missions.mavlink.transfer import ProtocolTimeouts, Succeeded
from tests.missions.mavlink.conftest import GCS, VEHICLE

FAST = ProtocolTimeouts(rtt=RttSettings(initial_rto_s=0.05, min_rto_s=0.01, max_rto_s=0.2),
                        transfer_timeout_s=5.0)


def _wire(msg: Any, mav: d.MAVLink) -> Any:
    """What the other end parses: packed by the sender's MAVLink, decoded on arrival."""
    return d.MAVLink(None).decode(bytearray(msg.pack(mav)))


def _vehicle(server: MissionServer, inbox: asyncio.Queue[Any], *,
             drop: Callable[[Any], bool] = lambda _m: False) -> Callable[[Any], None]:
    """A send function that hands the GCS's frames to ``server`` and queues its answers."""
    gcs = d.MAVLink(None, srcSystem=GCS[0], srcComponent=GCS[1])
    vehicle = d.MAVLink(None, srcSystem=VEHICLE[0], srcComponent=VEHICLE[1])
    loop = asyncio.get_running_loop()

    def send(msg: Any) -> None:
        for answer in server.on_message(_wire(msg, gcs), loop.time()):
            if not drop(answer):
                loop.call_soon(inbox.put_nowait, _wire(answer, vehicle))
    return send


def _download_client() -> DownloadClient:
    return DownloadClient(target_system=VEHICLE[0], target_component=VEHICLE[1], timeouts=FAST,
                          source_system=GCS[0], source_component=GCS[1])


def test_a_download_is_driven_to_the_vehicles_rows(server: MissionServer,
                                                   old_rows: list[ItemRow]) -> None:
    async def main() -> Any:
        inbox: asyncio.Queue[Any] = asyncio.Queue()
        machine = _download_client()
        await drive(machine, inbox=inbox, send=_vehicle(server, inbox))
        return machine.result
    result = asyncio.run(main())
    assert isinstance(result, Succeeded) and result.count == len(old_rows)


def test_a_lost_answer_is_asked_for_again_at_the_machines_deadline(
        server: MissionServer) -> None:
    """The first MISSION_COUNT is lost: the driver ticks the machine at its retransmission
    timeout with nothing in the inbox, and the repeated request completes the download."""
    lost: list[Any] = []

    def drop_first_count(msg: Any) -> bool:
        if msg.get_type() == "MISSION_COUNT" and not lost:
            lost.append(msg)
            return True
        return False

    async def main() -> Any:
        inbox: asyncio.Queue[Any] = asyncio.Queue()
        machine = _download_client()
        await drive(machine, inbox=inbox, send=_vehicle(server, inbox, drop=drop_first_count))
        return machine
    machine = asyncio.run(main())
    assert lost and isinstance(machine.result, Succeeded) and machine.frames_repeated >= 1


def test_a_busy_inbox_does_not_starve_the_machines_timer(server: MissionServer) -> None:
    """Messages that are not the machine's arrive every millisecond; the lost answer is still
    asked for again on time and the download ends well within its overall time."""
    async def main() -> tuple[Any, float]:
        loop = asyncio.get_running_loop()
        inbox: asyncio.Queue[Any] = asyncio.Queue()
        other = d.MAVLink(None, srcSystem=9, srcComponent=1)
        beat = d.MAVLink_heartbeat_message(2, 12, 0, 0, 4, 3)

        async def flood() -> None:
            while True:
                inbox.put_nowait(_wire(beat, other))
                await asyncio.sleep(0.001)

        lost: list[Any] = []

        def drop_first(msg: Any) -> bool:
            if not lost:
                lost.append(msg)
                return True
            return False

        task = asyncio.create_task(flood())
        machine = _download_client()
        t0 = loop.time()
        try:
            await drive(machine, inbox=inbox, send=_vehicle(server, inbox, drop=drop_first))
        finally:
            task.cancel()
        return machine.result, loop.time() - t0
    result, took_s = asyncio.run(main())
    assert isinstance(result, Succeeded) and took_s < FAST.transfer_timeout_s / 2
