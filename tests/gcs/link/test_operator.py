"""`gcs start` on the shared link: heartbeat, arm, start, each command acknowledged or retried."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from typing import Any

import pytest

from gcs.link.operator import OperatorError, arm_and_start
from missions.commands import MavCmd
from missions.mavlink import uav_replan_dialect as d
from tests.gcs.fakes import FakeVehicle, free_udp_port

pytestmark = [pytest.mark.integration, pytest.mark.timeout(30)]


class CommandedVehicle(FakeVehicle):
    """Answers COMMAND_LONG addressed to it with ``result``; ignores the first ``lose`` ones."""

    def __init__(self, gcs_port: int, *, result: int = d.MAV_RESULT_ACCEPTED, lose: int = 0,
                 answer: bool = True) -> None:
        super().__init__(gcs_port)
        self.result, self.lose, self.answer = result, lose, answer
        self.commands: list[Any] = []

    def on_message(self, msg: Any, now_s: float) -> list[Any]:
        if msg.get_type() != "COMMAND_LONG" or msg.target_system != self.system_id:
            return super().on_message(msg, now_s)
        self.commands.append(msg)
        if not self.answer or len(self.commands) <= self.lose:
            return []
        return [self.mav.command_ack_encode(msg.command, self.result)]


@contextlib.contextmanager
def _vehicle(**kwargs: Any) -> Iterator[tuple[CommandedVehicle, str]]:
    port = free_udp_port()
    vehicle = CommandedVehicle(port, **kwargs)
    vehicle.start()
    try:
        yield vehicle, f"udpin:127.0.0.1:{port}"
    finally:
        vehicle.stop()


def test_the_vehicle_is_armed_then_its_mission_started() -> None:
    with _vehicle() as (vehicle, url):
        res = arm_and_start(url, system_id=1, wait_s=5.0)
    assert [int(c.command) for c in vehicle.commands] == [MavCmd.COMPONENT_ARM_DISARM,
                                                          MavCmd.MISSION_START]
    assert [(c.target_system, c.target_component, c.param1) for c in vehicle.commands] == [
        (1, 1, 1.0), (1, 1, 0.0)]
    assert 0.0 <= res.armed_s <= res.started_s and res.system_id == 1


def test_a_lost_ack_is_asked_for_again_with_confirmation_one() -> None:
    with _vehicle(lose=1) as (vehicle, url):
        arm_and_start(url, system_id=1, wait_s=5.0)
    assert [(int(c.command), c.confirmation) for c in vehicle.commands] == [
        (MavCmd.COMPONENT_ARM_DISARM, 0), (MavCmd.COMPONENT_ARM_DISARM, 1),
        (MavCmd.MISSION_START, 0)]


def test_a_refused_arm_names_the_vehicle_command_and_result() -> None:
    with _vehicle(result=d.MAV_RESULT_DENIED) as (vehicle, url):
        with pytest.raises(OperatorError, match="vehicle 1 refused command 400: result 2"):
            arm_and_start(url, system_id=1, wait_s=5.0)
    assert len(vehicle.commands) == 1


def test_an_unanswered_arm_fails_after_three_attempts() -> None:
    with _vehicle(answer=False) as (vehicle, url):
        t0 = time.monotonic()
        with pytest.raises(OperatorError, match="vehicle 1 did not acknowledge command 400"):
            arm_and_start(url, system_id=1, wait_s=5.0)
    assert [c.confirmation for c in vehicle.commands] == [0, 1, 2]
    assert time.monotonic() - t0 >= 3.0


def test_no_heartbeat_in_time_says_so() -> None:
    url = f"udpin:127.0.0.1:{free_udp_port()}"
    with pytest.raises(OperatorError, match=rf"no heartbeat from vehicle 7 within 0.5 s on {url}"):
        arm_and_start(url, system_id=7, wait_s=0.5)
