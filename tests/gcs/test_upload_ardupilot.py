"""`gcs upload` beside an ArduPilot-flavoured vehicle (our simulator with --flavour ardupilot)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from missions.items import Flavour
from missions.scenario import Scenario

pytestmark = [pytest.mark.integration, pytest.mark.timeout(90)]


def test_upload_to_ardupilot_keeps_home_at_seq_zero(default_scenario: Scenario, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """The verified upload to an ArduPilot vehicle is one row longer: home at seq 0."""
    from mavlink_sim.config import SimConfig
    from tests.mavlink_sim.live import SimThread, free_udp_port

    gcs = os.path.join(os.path.dirname(sys.executable), "gcs")
    counts = {}
    for flavour in (Flavour.PX4, Flavour.ARDUPILOT):
        port = free_udp_port()
        config = SimConfig(scenario=default_scenario, flavour=flavour, speedup=1.0,
                           autostart=False, gcs_port=port, companion_port=free_udp_port())
        with SimThread(config):
            res = subprocess.run(
                [gcs, "upload", "--scenario", "default", "--connect", f"udpin:127.0.0.1:{port}",
                 "--flavour", flavour.value, "--json", "--wait", "10",
                 "--state-dir", str(tmp_path / flavour.value)],
                capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL,
                env={**os.environ, "MAVLINK20": "1"})
        assert res.returncode == 0, res.stdout + res.stderr
        counts[flavour] = json.loads(res.stdout.strip().splitlines()[-1])["items"]
    assert counts[Flavour.ARDUPILOT] == counts[Flavour.PX4] + 1
