"""One replanning flight of the default scenario beside PX4 SITL (SIH), for the tests that need
more around it than ``gcs demo --sitl px4`` has: another ground station on PX4's GCS port, the
GCS on a MAVLink instance of its own, the agent's link through a router.

It is the demo's flight (``gcs.sitl``: the scenario's vehicle and pack on PX4, the fault through
PX4's battery-simulator parameters at the scenario's onset, the outcome from what PX4 reports),
with the GCS's vehicle link and the agent's route to the GCS given by the test.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

from gcs.demo.processes import ProcessGroup, bin_path, free_udp_ports, processes, wait_for_line
from gcs.sitl.autopilot import Sitl, sitl_scenario
from gcs.sitl.flight import _record, _until_it_works
from gcs.sitl.link import watch
from gcs.sitl.px4 import px4
from missions.loader import load_scenario
from missions.scenario import Scenario
from tests.sitl import docs_commands

SPEEDUP = 3.0  # as docs/sitl.md runs the demo: the machine is shared
WALL_LIMIT_S = 2400.0 / SPEEDUP + 120.0


@dataclass(frozen=True, slots=True, kw_only=True)
class AgentRoute:
    """How the agent reaches the GCS: its ``--gcs`` URL and the GCS's ``--connect`` for it."""

    agent_gcs_url: str
    gcs_agent_url: str


@dataclass(frozen=True, slots=True, kw_only=True)
class FlightResult:
    record: dict[str, object]  # the demo's run record (gcs.sitl.flight)
    upload: dict[str, object]  # ``gcs upload --json`` of the original mission
    serve_log: str
    agent_log: str
    wall_s: float


def px4_binary() -> Path:
    value = os.environ.get("PX4_SITL")
    if not value:
        pytest.skip("PX4_SITL is not set: the path of PX4's SITL binary "
                    "(build/px4_sitl_default/bin/px4)")
    path = Path(value)
    if not path.is_file() or not os.access(path, os.X_OK):
        pytest.fail(f"PX4_SITL={value}: not an executable file")
    return path


def scenario_for_px4(out: Path) -> Scenario:
    """The default scenario as ``gcs demo --sitl px4`` flies it (flat SITL model, calm)."""
    return load_scenario(str(sitl_scenario(load_scenario("default"), out / "scenario.yaml",
                                           vehicle_name="px4-sih", calm=True)))


def direct_route(group: ProcessGroup) -> AgentRoute:
    """The default: the agent sends straight to a UDP port the GCS listens on."""
    (port,) = free_udp_ports(1)
    return AgentRoute(agent_gcs_url=f"udpout:127.0.0.1:{port}",
                      gcs_agent_url=f"udpin:127.0.0.1:{port}")


def fly(workdir: Path, *, gcs_vehicle_url: str,
        route: Callable[[ProcessGroup], AgentRoute] = direct_route,
        after_boot: Callable[[Sitl], None] = lambda sitl: None,
        after_landing: Callable[[Sitl], None] = lambda sitl: None) -> FlightResult:
    """Boot PX4, run ``after_boot``, then upload, serve, run the agent, start and watch the
    flight to its landing; ``after_landing`` runs before PX4 stops."""
    binary = px4_binary()
    scenario = scenario_for_px4(workdir)
    logs = workdir / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    state = workdir / "gcs-state"
    t0 = time.monotonic()
    with px4(binary, workdir / "px4", scenario, speedup=SPEEDUP) as sitl, \
            processes(logs) as group:
        after_boot(sitl)
        _until_it_works(group, [bin_path("gcs"), "upload", "--scenario", str(scenario.source),
                                "--connect", gcs_vehicle_url, "--vehicle", "1", "--state-dir",
                                str(state), "--wait", "60", "--json"], name="upload",
                        within_s=120)
        upload = _last_json((logs / "upload.log").read_text(errors="replace"))
        agent_route = route(group)
        serve = group.start("serve", [
            bin_path("gcs"), "serve", "--scenario", str(scenario.source), "--connect",
            gcs_vehicle_url, "--connect", agent_route.gcs_agent_url, "--state-dir", str(state),
            "--plain"])
        wait_for_line(serve, r"event=serving", timeout_s=120)
        settings = workdir / "agent.yaml"
        settings.write_text(sitl.agent_settings, encoding="utf-8")
        agent = group.start("agent", [
            bin_path("onboard"), "run", "--connect", sitl.companion_url, "--scenario",
            str(scenario.source), "--plain", "--config", str(settings), "--gcs",
            agent_route.agent_gcs_url])
        wait_for_line(agent, r"event=agent_ready", timeout_s=60)
        _until_it_works(group, [bin_path("gcs"), "start", "--connect", sitl.spare_url,
                                "--vehicle", "1"], name="start", within_s=120)
        seen = watch(sitl, scenario, state, wall_limit_s=WALL_LIMIT_S)
        record = _record(scenario, seen, agent.log_path, replanning=True)
        after_landing(sitl)
        return FlightResult(record=record, upload=upload,
                            serve_log=serve.log_path.read_text(errors="replace"),
                            agent_log=agent.log_path.read_text(errors="replace"),
                            wall_s=round(time.monotonic() - t0, 1))


def _last_json(log: str) -> dict[str, object]:
    for line in reversed(log.splitlines()):
        if line.startswith("{"):
            return dict(json.loads(line))
    raise AssertionError(f"no JSON record in the upload's output:\n{log[-2000:]}")


UPLOADED = re.compile(r"event=replan_status .*state=uploaded .*crc32=([0-9a-f]{8})")


def replan_crcs(serve_log: str) -> list[int]:
    """The CRC32 (our canonical form) of every replan the daemon uploaded and verified."""
    return [int(m.group(1), 16) for line in serve_log.splitlines()
            if (m := UPLOADED.search(line))]


def start_gcs_instance() -> None:
    """PX4's second MAVLink instance for our GCS (UDP 14560), by the command docs/sitl.md gives
    ("Beside QGroundControl")."""
    command = docs_commands.one(docs_commands.section("Beside QGroundControl"), "mavlink start")
    res = subprocess.run(docs_commands.argv(command, px4_build=px4_binary().parents[1]),
                         capture_output=True, text=True, timeout=30, stdin=subprocess.DEVNULL,
                         check=False)
    assert res.returncode == 0, res.stdout + res.stderr
