"""Rows and a vehicle/GCS bus shared by the mission-protocol tests."""

from __future__ import annotations

import math

import pytest

from missions.commands import MavCmd, MavFrame, MissionType
from missions.items import ItemRow, mission_to_rows
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.mission_server import MissionReplaced, MissionServer, ServerConfig
from missions.mission import Mission, MissionItem, waypoint
from tests.missions.mavlink.wire import Bus

VEHICLE = (1, 1)
GCS = (GCS_SYSTEM_ID, GCS_COMPONENT_ID)
AGENT = (1, AGENT_COMPONENT_ID)


def make_rows(n: int, *, lat0_deg: float = 47.397, alt_m: float = 30.0) -> list[ItemRow]:
    items: list[MissionItem] = [
        waypoint(
            lat_deg=lat0_deg + 1e-4 * i, lon_deg=8.545 + 1e-4 * i, alt_rel_m=alt_m, hold_s=float(i)
        )
        for i in range(n - 1)
    ]
    # A speed change: frame MISSION, z NaN, as MAVSDK uploads it.
    items.insert(
        1,
        MissionItem(
            command=MavCmd.DO_CHANGE_SPEED,
            frame=MavFrame.MISSION,
            param1=1.0,
            param2=5.0,
            param3=-1.0,
            z=math.nan,
        ),
    )
    return mission_to_rows(Mission(items=tuple(items[:n])))


@pytest.fixture
def old_rows() -> list[ItemRow]:
    return make_rows(4, lat0_deg=47.0)


@pytest.fixture
def new_rows() -> list[ItemRow]:
    return make_rows(7)


class Recorder:
    def __init__(self) -> None:
        self.events: list[MissionReplaced] = []

    def __call__(self, event: MissionReplaced) -> None:
        self.events.append(event)


@pytest.fixture
def events() -> Recorder:
    return Recorder()


@pytest.fixture
def server(old_rows: list[ItemRow], events: Recorder) -> MissionServer:
    srv = MissionServer(
        ServerConfig(system_id=VEHICLE[0], component_id=VEHICLE[1]), on_replaced=events
    )
    srv.load(MissionType.MISSION, old_rows)
    return srv


@pytest.fixture
def bus(server: MissionServer) -> Bus:
    b = Bus()
    b.add("vehicle", server, system=VEHICLE[0], component=VEHICLE[1])
    return b
