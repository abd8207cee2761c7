"""A client that starts a mission upload and vanishes (its socket closed mid-transfer) never
blocks the simulator: heartbeats and telemetry go on at their rates on the other link while the
vehicle re-requests items from nobody; the abandoned transfer times out; a later upload from
another client succeeds. In-thread simulator, real UDP on 127.0.0.1."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import pytest

from missions.items import Flavour
from missions.mavlink.transfer import ProtocolTimeouts, Succeeded
from missions.scenario import Scenario
from mavlink_sim.config import SimConfig
from mavlink_sim.plan import original_rows
from tests.hardening.signed import client, collect, crc, renumbered, upload, wait_for
from tests.mavlink_sim.live import SimThread, free_udp_port

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]


@pytest.fixture
def sim(default_scenario: Scenario) -> Iterator[tuple[SimThread, int, int]]:
    gcs_port, companion_port = free_udp_port(), free_udp_port()
    config = SimConfig(scenario=default_scenario, speedup=5.0, autostart=True,
                       gcs_port=gcs_port, companion_port=companion_port)
    with SimThread(config) as thread:
        yield thread, gcs_port, companion_port


def _gaps(msgs: list[Any], kind: str) -> tuple[int, float]:
    """How many of ``kind`` and the longest wall gap between them (arrival order)."""
    times = [t for t, m in msgs if m.get_type() == kind]
    gaps = [b - a for a, b in zip(times, times[1:], strict=False)]
    return len(times), max(gaps, default=float("inf"))


@pytest.mark.slow  # over 10 s: make test-all runs it
def test_a_vanished_uploader_never_blocks_the_vehicle(sim: tuple[SimThread, int, int]) -> None:
    """MISSION_COUNT and two items, then the socket closes. For the next 5.5 s the companion
    link still sees 1 Hz heartbeats and position telemetry; the vehicle keeps its mission, drops
    the transfer after its 5 s protocol timeout, and another GCS's upload then succeeds."""
    thread, gcs_port, companion_port = sim
    ep = thread.vehicle_endpoint
    rows = renumbered(original_rows(thread.config.scenario, Flavour.PX4)[2:])
    before = thread.call(lambda: ep.missions.stored(0))
    watcher = client(f"udpin:127.0.0.1:{companion_port}", key=None, system=200, component=1)
    ghost = client(f"udpin:127.0.0.1:{gcs_port}", key=None)
    ghost.mav.mission_count_send(1, 1, len(rows), 0)
    for k in range(2):
        req = wait_for(ghost, ["MISSION_REQUEST_INT", "MISSION_REQUEST"],
                       condition=lambda m, k=k: m.seq == k)
        assert req is not None
        r = rows[k]
        ghost.mav.mission_item_int_send(1, 1, r.seq, r.frame, r.command, r.current,
                                        r.autocontinue, r.param1, r.param2, r.param3, r.param4,
                                        r.x, r.y, r.z, 0)
    ghost.close()  # gone mid-transfer, no ACK, no cancel
    assert thread.call(lambda: ep.missions.busy)
    stamped: list[tuple[float, Any]] = []
    deadline = time.monotonic() + ep.missions.config.timeouts.protocol_s + 0.5
    while time.monotonic() < deadline:
        for m in collect(watcher, 0.05):
            stamped.append((time.monotonic(), m))
    beats, beat_gap = _gaps(stamped, "HEARTBEAT")
    positions, position_gap = _gaps(stamped, "GLOBAL_POSITION_INT")
    assert beats >= 2 and beat_gap < 1.6, (beats, beat_gap)
    assert positions >= 10 and position_gap < 1.0, (positions, position_gap)
    assert not thread.call(lambda: ep.missions.busy)  # abandoned: 5 s without a word
    assert crc(thread.call(lambda: ep.missions.stored(0))) == crc(before)
    later = client(f"udpin:127.0.0.1:{gcs_port}", key=None, system=250, component=190)
    try:
        t0 = time.monotonic()
        result = upload(later, rows, timeouts=ProtocolTimeouts(transfer_timeout_s=3.0))
        assert isinstance(result, Succeeded), result
        assert time.monotonic() - t0 < 3.0
        assert crc(thread.call(lambda: ep.missions.stored(0))) == crc(rows)
        assert crc(thread.call(lambda: tuple(ep.vehicle.rows))) == crc(rows)
    finally:
        later.close()
        watcher.close()
