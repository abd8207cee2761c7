"""One flight of a scenario's mission beside a SITL autopilot, with or without replanning.

The real tools do the work, each its own process: ``gcs upload`` puts the original mission on
the vehicle, ``onboard run`` watches it over the companion port, ``gcs start`` arms and starts
it, and with replanning ``gcs serve`` listens on the vehicle's GCS port and for the agent on its
own UDP link (stock firmware does not forward our dialect). A watcher on the spare port injects
the scenario's fault when its onset comes (vehicle seconds after take-off), as the parameters
the autopilot's launcher chose (``Sitl.fault``), and records what the autopilot reports: modes,
waypoints reached, where it landed and disarmed.
"""

from __future__ import annotations

import math
import re
import time
from datetime import datetime
from pathlib import Path

from gcs.demo.processes import DemoError, ProcessGroup, bin_path, free_udp_ports, wait_for_line
from gcs.sitl.autopilot import Sitl
from gcs.sitl.link import Watch, watch
from missions.geo import geodetic_to_enu
from missions.scenario import Scenario

AT_BASE_M = 5.0


def fly(sitl: Sitl, scenario: Scenario, group: ProcessGroup, *, replanning: bool,
        speedup: float, wall_limit_s: float) -> dict[str, object]:
    """Fly the scenario's original mission once; the demo's run record."""
    state = sitl.workdir / "gcs-state"
    # ArduPilot refuses missions (MAV_MISSION_NO_SPACE) for its first seconds after boot.
    _until_it_works(group, [bin_path("gcs"), "upload", "--scenario", str(scenario.source),
                            "--connect", sitl.gcs_url, "--vehicle", "1", "--state-dir",
                            str(state), "--wait", "60"], name="upload", within_s=120)
    agent_argv = [bin_path("onboard"), "run", "--connect", sitl.companion_url, "--scenario",
                  str(scenario.source), "--plain"]
    if sitl.agent_settings:
        settings = sitl.workdir / "agent.yaml"
        settings.write_text(sitl.agent_settings, encoding="utf-8")
        agent_argv += ["--config", str(settings)]
    if replanning:
        (port,) = free_udp_ports(1)
        agent_argv += ["--gcs", f"udpout:127.0.0.1:{port}"]
        serve = group.start("serve", [
            bin_path("gcs"), "serve", "--scenario", str(scenario.source), "--connect", sitl.gcs_url,
            "--connect", f"udpin:127.0.0.1:{port}", "--state-dir", str(state), "--plain"])
        wait_for_line(serve, r"event=serving", timeout_s=120)
    agent = group.start("agent", agent_argv)
    wait_for_line(agent, r"event=agent_ready", timeout_s=60)
    # ... and both refuse AUTO until their estimator has an absolute position.
    _until_it_works(group, [bin_path("gcs"), "start", "--connect", sitl.spare_url, "--vehicle",
                            "1"], name="start", within_s=120)
    seen = watch(sitl, scenario, state, wall_limit_s=wall_limit_s)
    return _record(scenario, seen, agent.log_path, replanning=replanning)


def _until_it_works(group: ProcessGroup, argv: list[str], *, name: str,
                    within_s: float) -> None:
    deadline = time.monotonic() + within_s
    while True:
        try:
            group.run(name, argv, timeout_s=within_s)
            return
        except DemoError:
            if time.monotonic() > deadline:
                raise
            time.sleep(2.0)


_ASSESSMENT = re.compile(r"^(\S+ \S+) .*event=assessment .*battery_time_s=(\S+)")
_REQUEST = re.compile(r"^(\S+ \S+) .*event=replan_request_sent")


def _log_time(stamp: str) -> float:
    return datetime.strptime(stamp, "%Y-%m-%d %H:%M:%S,%f").timestamp()


def _record(scenario: Scenario, watch: Watch, agent_log: Path, *,
            replanning: bool) -> dict[str, object]:
    lines = agent_log.read_text(errors="replace").splitlines()
    left = [float(m.group(2)) for line in lines if (m := _ASSESSMENT.match(line))]
    requests = [_log_time(m.group(1)) for line in lines if (m := _REQUEST.match(line))]
    to_base = _distance_to_base_m(scenario, watch.position_lla)
    result = "landed_at_base" if to_base <= AT_BASE_M else "landed_elsewhere"
    originals = set(scenario.waypoint_ids)
    r = scenario.replanning
    record: dict[str, object] = {
        "replanning": replanning, "outcome": result,
        "margin_s": left[-1] if left else 0.0,
        "reward": sum(r.reward_original if w in originals else r.reward_alternate
                      for w in watch.reached),
        "waypoints_reached": watch.reached, "reason": None,
        "distance_to_base_m": round(to_base, 2), "flight_time_s": round(watch.flight_s, 1),
        "requests": len(requests), "autopilot_texts": watch.texts,
    }
    if replanning:
        latencies = [next((t - sent for t in watch.resumed_at if t > sent), math.nan)
                     for sent in requests]
        done = [x for x in latencies if math.isfinite(x)]
        record["replan_latency_s"] = round(done[0], 3) if done else None
        record["replan_latencies_s"] = [round(x, 3) for x in done]
        record["replans"] = len(done)
    return record


def _distance_to_base_m(scenario: Scenario, lla: tuple[float, float, float] | None) -> float:
    if lla is None:
        return math.inf
    east, north, _ = geodetic_to_enu(scenario.environment.origin, lla)
    base = scenario.environment.base
    return float(math.hypot(east - base.east_m, north - base.north_m))
