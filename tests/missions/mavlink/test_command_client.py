"""COMMAND_LONG and its COMMAND_ACK: send, wait, send again with confirmation counted up, settle."""

from __future__ import annotations

import asyncio
import math
from typing import Any

import pytest

from missions.commands import MavCmd
from missions.mavlink import uav_replan_dialect as d
from missions.mavlink.command_client import CommandClient, CommandTimeouts, MavResult
from missions.mavlink.driver import drive

TIMEOUTS = CommandTimeouts(ack_timeout_s=0.5, attempts=3)


def _client(**kwargs: Any) -> CommandClient:
    return CommandClient(MavCmd.DO_SET_MODE, [1.0, 4.0], target_system=1, target_component=1,
                         timeouts=kwargs.pop("timeouts", TIMEOUTS), **kwargs)


def _ack(result: int, *, command: int = MavCmd.DO_SET_MODE, system: int = 1) -> Any:
    msg = d.MAVLink_command_ack_message(command, result)
    mav = d.MAVLink(None, srcSystem=system, srcComponent=1)
    return d.MAVLink(None).decode(bytearray(msg.pack(mav)))


def test_the_command_goes_out_padded_to_seven_params_with_confirmation_zero() -> None:
    [msg] = _client().start(0.0)
    assert (msg.command, msg.confirmation, msg.target_system, msg.target_component) == (
        MavCmd.DO_SET_MODE, 0, 1, 1)
    assert [msg.param1, msg.param2, msg.param3, msg.param7] == [1.0, 4.0, 0.0, 0.0]


def test_params_are_sent_as_given_nan_included() -> None:
    [msg] = CommandClient(MavCmd.MISSION_START, [0.0, 0.0, math.nan], target_system=1,
                          target_component=1).start(0.0)
    assert math.isnan(msg.param3)


def test_accepted_settles_it() -> None:
    c = _client()
    c.start(0.0)
    c.on_message(_ack(MavResult.ACCEPTED), 0.1)
    assert c.done and c.result is not None and c.result.accepted and c.result.attempts == 1


def test_an_unanswered_attempt_is_repeated_with_confirmation_counted_up() -> None:
    c = _client()
    c.start(0.0)
    assert c.on_tick(0.49) == [] and c.next_deadline_s == pytest.approx(0.5)
    [again] = c.on_tick(0.5)
    assert again.confirmation == 1 and c.attempts == 2


def test_no_answer_after_the_last_attempt_gives_up() -> None:
    c = _client()
    c.start(0.0)
    sent = c.on_tick(0.5) + c.on_tick(1.0) + c.on_tick(1.5)
    assert [m.confirmation for m in sent] == [1, 2]
    assert c.done and c.result is not None and c.result.result is None
    assert c.result.attempts == 3 and c.result.result_name == "no answer"


def test_in_progress_keeps_the_wait_open() -> None:
    c = _client()
    c.start(0.0)
    c.on_message(_ack(MavResult.IN_PROGRESS), 0.4)
    assert c.on_tick(0.6) == [] and not c.done and c.next_deadline_s == pytest.approx(0.9)


def test_a_refusal_ends_it_at_once_and_names_the_result() -> None:
    c = _client()
    c.start(0.0)
    c.on_message(_ack(MavResult.DENIED), 0.1)
    assert c.done and c.result is not None and not c.result.accepted
    assert c.result.result_name == "denied" and c.on_tick(5.0) == []


def test_an_ack_for_another_command_or_from_another_system_is_ignored() -> None:
    c = _client()
    c.start(0.0)
    c.on_message(_ack(MavResult.DENIED, command=MavCmd.MISSION_START), 0.1)
    c.on_message(_ack(MavResult.DENIED, system=2), 0.1)
    assert not c.done


def test_more_than_seven_params_is_a_value_error() -> None:
    with pytest.raises(ValueError, match="8 params"):
        CommandClient(MavCmd.DO_SET_MODE, [0.0] * 8, target_system=1, target_component=1)


@pytest.mark.parametrize("bad", [{"ack_timeout_s": 0.0}, {"ack_timeout_s": math.nan},
                                 {"attempts": 0}])
def test_timeouts_are_checked(bad: dict[str, float]) -> None:
    with pytest.raises(ValueError, match="CommandTimeouts"):
        CommandTimeouts(**bad)  # type: ignore[arg-type]


def test_driven_with_a_silent_vehicle_it_gives_up_after_its_attempts() -> None:
    """Over the shared driver: three sends 50 ms apart, then no answer."""
    async def main() -> tuple[list[Any], float, CommandClient]:
        loop = asyncio.get_running_loop()
        sent: list[Any] = []
        c = _client(timeouts=CommandTimeouts(ack_timeout_s=0.05, attempts=3))
        t0 = loop.time()
        await drive(c, inbox=asyncio.Queue(), send=sent.append)
        return sent, loop.time() - t0, c
    sent, took_s, c = asyncio.run(main())
    assert [m.confirmation for m in sent] == [0, 1, 2]
    assert c.result is not None and c.result.result is None
    assert 0.15 <= took_s < 1.0
