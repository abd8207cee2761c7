"""A signed replan end to end, every part a real process with the same key (file flag for some,
environment for others): ``mavlink-sim run``, ``onboard run``, ``gcs upload``, ``gcs serve`` and
``gcs start``. The cell loss is detected, the GCS plans and uploads, the agent verifies and
resumes; no link refused a genuine frame as a bad signature."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.hardening.procs import processes
from tests.hardening.signed import PASSPHRASE, key_file, leaks_key
from tests.mavlink_sim.live import free_udp_port

pytestmark = [pytest.mark.integration, pytest.mark.timeout(150)]
SPEEDUP = 20.0


def test_a_signed_replan_completes_end_to_end(tmp_path: Path) -> None:
    """Upload, start, fault, REPLAN_REQUEST, plan, upload, REPLAN_STATUS(uploaded), resume."""
    gcs_port, agent_port, operator_port = (free_udp_port() for _ in range(3))
    keyf = str(key_file(tmp_path))
    state = str(tmp_path / "state")
    with processes(tmp_path) as procs:
        sim = procs.start("sim", [
            "mavlink_sim", "run", "--scenario", "default", "--speedup", str(SPEEDUP),
            "--link", f"udpout:127.0.0.1:{gcs_port}", "--link", f"udpout:127.0.0.1:{agent_port}",
            "--link", f"udpout:127.0.0.1:{operator_port}", "--signing-key-file", keyf])
        sim.wait_line(r"ready", 30.0)
        agent = procs.start("agent", [
            "onboard.cli", "run", "--connect", f"udpin:127.0.0.1:{agent_port}", "--scenario",
            "default", "--plain"], env={"UAV_REPLAN_SIGNING_KEY": PASSPHRASE})
        agent.wait_line(r"event=agent_ready", 30.0)
        procs.run("upload", ["gcs", "upload", "--scenario", "default", "--connect",
                             f"udpin:127.0.0.1:{gcs_port}", "--json", "--state-dir", state,
                             "--signing-key-file", keyf])
        serve = procs.start("serve", [
            "gcs", "serve", "--connect", f"udpin:127.0.0.1:{gcs_port}", "--plain", "--scenario",
            "default", "--state-dir", state, "--workers", "1"],
            env={"UAV_REPLAN_SIGNING_KEY_FILE": keyf})
        serve.wait_line(r"event=vehicle_seen", 40.0)
        procs.run("start", ["gcs", "start", "--connect", f"udpin:127.0.0.1:{operator_port}",
                            "--json"], env={"UAV_REPLAN_SIGNING_KEY": PASSPHRASE})
        agent.wait_line(r"event=decision action=hold_and_request_replan", 60.0)
        serve.wait_line(r"event=replan_status .*state=uploaded", 30.0)
        agent.wait_line(r"event=decision action=resume", 20.0)
        logs = {p.name: p.text() for p in (sim, agent, serve)}
    for name, text in logs.items():
        assert "bad signature" not in text, f"{name} refused a genuine frame:\n{text[-2000:]}"
        assert not leaks_key(text), f"{name} logged the key"
