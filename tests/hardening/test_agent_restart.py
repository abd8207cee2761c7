"""The agent killed (SIGKILL) mid-flight and started again: it rebuilds its state from the
vehicle (mission downloaded, mode and phase from telemetry), keeps flying the same mission, and
still detects the cell loss and decides (hold, request; RTL after its plan timeout: no GCS here).
Real processes: ``mavlink-sim run`` and ``onboard run`` twice."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from missions.items import Flavour
from missions.loader import load_scenario
from mavlink_sim.plan import original_rows
from tests.hardening.procs import processes
from tests.mavlink_sim.live import free_udp_port

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]
AGENT_ENV = {"UAV_AGENT_POLICY__PLAN_TIMEOUT_S": "3"}


def test_a_restarted_agent_rebuilds_its_state_and_keeps_deciding(tmp_path: Path) -> None:
    """First agent ready at ~110-140 s, killed; the second is ready with the vehicle's mission
    (same item count), in phase flying, mode MISSION; it then detects the 207 s cell loss,
    holds and requests, and returns at the timeout."""
    gcs_port, companion_port = free_udp_port(), free_udp_port()
    items = len(original_rows(load_scenario("default"), Flavour.PX4))
    agent_argv = ["onboard.cli", "run", "--connect", f"udpin:127.0.0.1:{companion_port}",
                  "--scenario", "default", "--plain"]
    with processes(tmp_path) as procs:
        sim = procs.start("sim", [
            "mavlink_sim", "run", "--scenario", "default", "--autostart", "--start-at", "110",
            "--speedup", "10", "--gcs-port", str(gcs_port), "--companion-port",
            str(companion_port)])
        sim.wait_line(r"ready", 30.0)
        first = procs.start("agent", agent_argv, env=AGENT_ENV)
        ready1 = first.wait_line(r"event=agent_ready", 30.0)
        first.kill()
        assert "event=decision" not in first.text()
        second = procs.start("agent", agent_argv, env=AGENT_ENV)
        ready2 = second.wait_line(r"event=agent_ready", 30.0)
        fault = second.wait_line(r"event=fault type=cell_loss", 40.0)
        hold = second.wait_line(r"event=decision action=hold_and_request_replan", 20.0)
        rtl = second.wait_line(r"event=decision action=rtl", 20.0)
        assert sim.alive()
    t1 = float(re.search(r"vehicle_s=([\d.]+)", ready1).group(1))  # type: ignore[union-attr]
    t2 = float(re.search(r"vehicle_s=([\d.]+)", ready2).group(1))  # type: ignore[union-attr]
    # Each start takes seconds of wall time, tens of vehicle seconds at speed-up 10.
    assert 110.0 <= t1 < t2 < 207.0, (ready1, ready2)
    assert f"items={items}" in ready2 and "phase=flying" in ready2 and "mode=MISSION" in ready2, \
        ready2
    assert "timeout" in rtl, rtl
    assert fault and hold
