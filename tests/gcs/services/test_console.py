"""The live view renders vehicles, links and replans."""

from __future__ import annotations

import io
from concurrent.futures import ThreadPoolExecutor

from rich.console import Console

from gcs.services.console import render
from gcs.services.requests import Status
from gcs.services.store import MissionStore
from missions.mavlink.identity import AGENT_COMPONENT_ID
from missions.mavlink.replan import ReplanState
from missions.scenario import Scenario
from tests.gcs.fakes import free_udp_port, make_daemon


def test_render_shows_vehicles_and_replans(default_scenario: Scenario) -> None:
    """A vehicle row with its flavour and an uploaded replan with reward and latency."""
    with ThreadPoolExecutor(1) as pool:
        daemon = make_daemon(default_scenario, port=free_udp_port(), executor=pool,
                             store=MissionStore())
        try:
            daemon.registry.on_heartbeat(system_id=1, component_id=1, autopilot=12,
                                         vehicle_type=2, base_mode=128, custom_mode=0,
                                         link="udpin", now_s=0.0)
            daemon.replies.send(Status(system_id=1, component_id=AGENT_COMPONENT_ID, request_id=3,
                                       state=ReplanState.UPLOADED, item_count=18, crc32=1,
                                       reward=45.0, received_at_s=0.0), now_s=1.25)
            out = io.StringIO()
            Console(file=out, width=160).print(render(daemon, 2.0))
        finally:
            daemon.router.close()
    text = out.getvalue()
    assert "px4" in text and "uploaded" in text and "45" in text and "1.25" in text
