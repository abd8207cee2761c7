"""missions.commands against MAVLink's common.xml as pymavlink generates it: every value matches."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common

from missions.commands import MavCmd, MavFrame, MissionType


@pytest.mark.parametrize("cmd", list(MavCmd), ids=lambda c: c.name)
def test_mav_cmd_values_are_common_xml_s(cmd: MavCmd) -> None:
    """The fence and rally commands are NAV_FENCE_* and NAV_RALLY_POINT in common.xml."""
    name = f"MAV_CMD_{cmd.name}"
    if not hasattr(common, name):
        name = f"MAV_CMD_NAV_{cmd.name}"
    assert getattr(common, name) == cmd.value


@pytest.mark.parametrize("frame", list(MavFrame), ids=lambda f: f.name)
def test_mav_frame_values_are_common_xml_s(frame: MavFrame) -> None:
    assert getattr(common, f"MAV_FRAME_{frame.name}") == frame.value


@pytest.mark.parametrize("kind", list(MissionType), ids=lambda k: k.name)
def test_mission_type_values_are_common_xml_s(kind: MissionType) -> None:
    assert getattr(common, f"MAV_MISSION_TYPE_{kind.name}") == kind.value
