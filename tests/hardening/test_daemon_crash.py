"""The GCS daemon killed (SIGKILL) in the middle of a replan: the agent, holding, gets no plan
and falls back to RTL when its wait-for-plan timeout runs out; a daemon started again (same
state directory) serves the next request to a final answer. Real processes for the simulator,
the agent and both daemons; the next request is sent by the test through the vehicle's router."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.hardening.procs import processes
from tests.hardening.signed import client, wait_for
from tests.mavlink_sim.live import free_udp_port
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID

pytestmark = [pytest.mark.integration, pytest.mark.timeout(150)]
AGENT_ENV = {"UAV_AGENT_POLICY__PLAN_TIMEOUT_S": "4"}


@pytest.mark.slow  # over 10 s: make test-all runs it
def test_a_daemon_killed_mid_replan_leaves_rtl_and_a_restarted_one_serves(
        tmp_path: Path) -> None:
    """Kill at the daemon's RECEIVED; RTL ("timeout") about 4 s of (held, real-time) vehicle
    clock after the request; the restarted daemon answers a newer request with a final status."""
    gcs_port, agent_port, operator_port = (free_udp_port() for _ in range(3))
    state = str(tmp_path / "state")
    serve_argv = ["gcs", "serve", "--connect", f"udpin:127.0.0.1:{gcs_port}", "--plain",
                  "--scenario", "default", "--state-dir", state, "--workers", "1"]
    with processes(tmp_path) as procs:
        sim = procs.start("sim", [
            "mavlink_sim", "run", "--scenario", "default", "--speedup", "20",
            "--link", f"udpout:127.0.0.1:{gcs_port}", "--link", f"udpout:127.0.0.1:{agent_port}",
            "--link", f"udpout:127.0.0.1:{operator_port}"])
        sim.wait_line(r"ready", 30.0)
        agent = procs.start("agent", ["onboard.cli", "run", "--connect",
                                      f"udpin:127.0.0.1:{agent_port}", "--scenario", "default",
                                      "--plain"], env=AGENT_ENV)
        agent.wait_line(r"event=agent_ready", 30.0)
        procs.run("upload", ["gcs", "upload", "--scenario", "default", "--connect",
                             f"udpin:127.0.0.1:{gcs_port}", "--json", "--state-dir", state])
        serve = procs.start("serve", serve_argv)
        serve.wait_line(r"event=vehicle_seen", 40.0)
        procs.run("start", ["gcs", "start", "--connect", f"udpin:127.0.0.1:{operator_port}",
                            "--json"])
        received = serve.wait_line(r"event=replan_status .*state=received", 60.0)
        serve.kill()  # mid-replan: planning or uploading, no final status sent
        killed_text = serve.text()
        decision = agent.wait_line(r"event=decision action=hold_and_request_replan", 5.0)
        rtl = agent.wait_line(r"event=decision action=rtl", 30.0)
        request_id = int(re.search(r"request=(\d+)", decision).group(1))  # type: ignore[union-attr]
        assert f"request={request_id}" in received
        assert not re.search(rf"request={request_id}\b.*state=(uploaded|no_plan)", killed_text)
        assert "timeout" in rtl, rtl
        held_s = (float(re.search(r"vehicle_s=([\d.]+)", rtl).group(1))  # type: ignore[union-attr]
                  - float(re.search(r"vehicle_s=([\d.]+)", decision).group(1)))  # type: ignore[union-attr]
        assert 3.0 <= held_s <= 6.5, (decision, rtl)

        restarted = procs.start("serve", serve_argv)
        restarted.wait_line(r"event=vehicle_seen", 40.0)
        companion = client(f"udpin:127.0.0.1:{operator_port}", key=None, system=1,
                           component=AGENT_COMPONENT_ID)
        try:
            pos = wait_for(companion, "GLOBAL_POSITION_INT")
            current = wait_for(companion, "MISSION_CURRENT")
            assert pos is not None and current is not None
            next_id = request_id + 100
            companion.mav.replan_request_send(
                GCS_SYSTEM_ID, GCS_COMPONENT_ID, next_id, int(pos.time_boot_ms), int(pos.lat),
                int(pos.lon),
                pos.alt / 1000.0, max(int(current.seq), 1), 1500.0, 50.0, 300.0, 20.0, 30.0,
                2.0, 1, 0.25, 0.0, 0.0, 1.0, 0.0)
            final = restarted.wait_line(
                rf"event=replan_status .*request={next_id}\b.*state=(uploaded|no_plan)", 30.0)
        finally:
            companion.close()
        assert sim.alive() and agent.alive()
    assert final
