"""The onboard agent fuzzed: valid-CRC frames with mutated payloads of every
type it consumes (telemetry, HEARTBEAT, MISSION_*, COMMAND_ACK, REPLAN_STATUS, LEG_BUDGETS), in
process through its link's receive path (the bulk) and over UDP with signing on. Afterwards it
still runs, follows the vehicle clock, holds the vehicle's mission and answers LEG_BUDGETS.

Two findings of this suite, fixed in onboard/link/assembler.py and kept as regression tests: an
out-of-range HOME_POSITION made every later BATTERY_STATUS raise in the handler, and one frame
with a far-future time_boot_ms stopped all later telemetry samples."""

from __future__ import annotations

import asyncio
from typing import Any

import pytest

from onboard.link.assembler import TelemetryAssembler
from tests.hardening.fuzz import fuzz_agent
from tests.hardening.signed import KEY
from tests.onboard.integration.wire import PX4_MISSION_MODE, wire

pytestmark = [pytest.mark.timeout(60)]

HOME = (473977420, 85455940, 488000)

@pytest.mark.integration
def test_fuzzed_in_process_the_agent_stays_up_and_keeps_its_mission() -> None:
    """3000 mutated frames into the link's receive path: the agent's tasks run, no batch hangs,
    it holds the vehicle's mission and acknowledges a LEG_BUDGETS chunk."""
    report = asyncio.run(fuzz_agent(inputs=3000, seed=7))
    assert report.alive and report.still_serving, report.check
    assert report.hangs == 0


@pytest.mark.integration
def test_fuzzed_over_udp_and_signed_the_agent_stays_up_and_keeps_its_mission() -> None:
    """2000 validly signed mutated frames sent to the agent's port: the same checks."""
    report = asyncio.run(fuzz_agent(inputs=2000, seed=8, key=KEY, via="udp"))
    assert report.alive and report.still_serving, report.check
    assert report.hangs == 0


@pytest.mark.integration
def test_fuzzed_the_agent_logs_no_traceback_and_its_telemetry_stays_fresh() -> None:
    """Only clean refusals in the log, and samples still follow the clock."""
    report = asyncio.run(fuzz_agent(inputs=3000, seed=7))
    assert report.crashes == 0, report.crash_samples
    assert report.telemetry_fresh, report.check


def _battery(mav: Any) -> Any:
    return mav.battery_status_encode(0, 0, 0, 2500, [3900] * 4 + [65535] * 6, 1500, 1200, -1,
                                     90, 0, 0, [0, 0, 0, 0])


def _ready(a: TelemetryAssembler, ms: int) -> None:
    for build in (lambda m: m.heartbeat_encode(2, 12, 129, PX4_MISSION_MODE, 4),
                  lambda m: m.home_position_encode(*HOME, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0),
                  lambda m: m.system_time_encode(0, ms),
                  lambda m: m.global_position_int_encode(ms, HOME[0], HOME[1], 518000, 30000,
                                                         0, 0, 0, 0)):
        a.on_message(wire(build))


def test_an_out_of_range_home_position_does_not_break_later_samples() -> None:
    """HOME_POSITION latitude 132 deg (a fuzzed frame): the next BATTERY_STATUS still gives a
    sample about the last good home, and nothing raises."""
    a = TelemetryAssembler(system_id=1, series_cells=4)
    _ready(a, 100_000)
    a.on_message(wire(lambda m: m.home_position_encode(1_320_000_000, HOME[1], HOME[2], 0, 0, 0,
                                                       [1, 0, 0, 0], 0, 0, 0)))
    a.on_message(wire(lambda m: m.system_time_encode(0, 100_100)))
    assert a.on_message(wire(_battery)) is not None


def test_one_far_future_vehicle_time_does_not_stop_later_samples() -> None:
    """One SYSTEM_TIME at 2^32-1 ms (a fuzzed frame) then the vehicle's real clock again: the
    next BATTERY_STATUS at the real clock still gives a sample."""
    a = TelemetryAssembler(system_id=1, series_cells=4)
    _ready(a, 100_000)
    a.on_message(wire(lambda m: m.system_time_encode(0, 2**32 - 1)))
    a.on_message(wire(_battery))
    a.on_message(wire(lambda m: m.system_time_encode(0, 100_200)))
    assert a.on_message(wire(_battery)) is not None
