"""One flight of a scenario's mission beside ArduCopter SITL, with or without replanning.

The real tools do the work, each its own process: ``gcs upload`` puts the original mission on
the vehicle, ``onboard run`` watches it over the companion port, ``gcs start`` arms and starts
it, and with replanning ``gcs serve`` listens on the vehicle's GCS port and for the agent on its
own UDP link (stock firmware does not forward our dialect). A watcher on the spare port injects
the scenario's fault when its onset comes (vehicle seconds after take-off) and records what the
autopilot reports: modes, waypoints reached, where it landed and disarmed.

ArduCopter's simulated pack keeps its cell count, so a cell loss is injected as the energy drop
it causes: ``SIM_BATT_VOLTAGE`` set to a resting voltage re-bases the pack's state of charge on
that voltage (ArduPilot's SITL battery re-reads it when the parameter changes).
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

from gcs.demo_run import DemoError, ProcessGroup, _bin, free_udp_ports, wait_for_line
from gcs.services.store import MissionStore
from gcs.sitl.autopilot import Sitl
from missions.geo import geodetic_to_enu
from missions.scenario import Scenario

COPTER_AUTO, COPTER_BRAKE = 3, 17
AT_BASE_M = 5.0
FAULT_CELL_V = 3.70  # the resting voltage per cell the injected fault leaves the pack at
MAV_SEVERITY = ("EMERGENCY", "ALERT", "CRITICAL", "ERROR", "WARNING", "NOTICE", "INFO", "DEBUG")


@dataclass(slots=True, kw_only=True)
class Watch:
    """What the autopilot reported during the flight (wall times from ``time.time()``)."""

    armed_at: float | None = None
    boot_ms_at_arm: int | None = None
    last_boot_ms: int = 0
    fault_injected_at: float | None = None
    resumed_at: list[float] = field(default_factory=list)
    reached: list[str] = field(default_factory=list)
    texts: list[str] = field(default_factory=list)
    position_lla: tuple[float, float, float] | None = None
    disarmed: bool = False

    @property
    def flight_s(self) -> float:
        if self.boot_ms_at_arm is None:
            return 0.0
        return (self.last_boot_ms - self.boot_ms_at_arm) / 1000.0


def fly(sitl: Sitl, scenario: Scenario, group: ProcessGroup, *, replanning: bool,
        speedup: float, wall_limit_s: float) -> dict[str, object]:
    """Fly the scenario's original mission once; the demo's run record."""
    state = sitl.workdir / "gcs-state"
    # ArduPilot refuses missions (MAV_MISSION_NO_SPACE) for its first seconds after boot.
    _until_it_works(group, [_bin("gcs"), "upload", "--scenario", str(scenario.source),
                            "--connect", sitl.gcs_url, "--vehicle", "1", "--state-dir",
                            str(state), "--wait", "60"], name="upload", within_s=120)
    agent_argv = [_bin("onboard"), "run", "--connect", sitl.companion_url, "--scenario",
                  str(scenario.source), "--plain"]
    if replanning:
        (port,) = free_udp_ports(1)
        agent_argv += ["--gcs", f"udpout:127.0.0.1:{port}"]
        serve = group.start("serve", [
            _bin("gcs"), "serve", "--scenario", str(scenario.source), "--connect", sitl.gcs_url,
            "--connect", f"udpin:127.0.0.1:{port}", "--state-dir", str(state), "--plain"])
        wait_for_line(serve, r"event=serving", timeout_s=120)
    agent = group.start("agent", agent_argv)
    wait_for_line(agent, r"event=agent_ready", timeout_s=60)
    # ... and AUTO until its EKF has an absolute position (about 25 s after boot).
    _until_it_works(group, [_bin("gcs"), "start", "--connect", sitl.spare_url, "--vehicle",
                            "1"], name="start", within_s=120)
    watch = _watch(sitl, scenario, state, speedup=speedup, wall_limit_s=wall_limit_s)
    return _record(scenario, watch, agent.log_path, replanning=replanning)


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


def _watch(sitl: Sitl, scenario: Scenario, state: Path, *, speedup: float,
           wall_limit_s: float) -> Watch:
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(sitl.spare_url, source_system=255, source_component=158)
    try:
        if conn.wait_heartbeat(timeout=30) is None:
            raise DemoError(f"no heartbeat on {sitl.spare_url}")
        conn.mav.request_data_stream_send(1, 1, mavutil.mavlink.MAV_DATA_STREAM_ALL, 4, 1)
        watch, store, was_held = Watch(), MissionStore(state), False
        fault = scenario.fault
        deadline = time.monotonic() + wall_limit_s
        while time.monotonic() < deadline and not watch.disarmed:
            msg = conn.recv_match(blocking=True, timeout=1.0)
            if msg is None:
                continue
            was_held = _observe(watch, msg, store, was_held)
            if (fault is not None and watch.fault_injected_at is None
                    and watch.boot_ms_at_arm is not None and watch.flight_s >= fault.onset_s):
                volts = FAULT_CELL_V * scenario.vehicle.battery.series_cells
                conn.mav.param_set_send(1, 1, b"SIM_BATT_VOLTAGE", volts,
                                        mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
                watch.fault_injected_at = time.time()
        if not watch.disarmed:
            raise DemoError(f"the vehicle was still flying after {wall_limit_s:.0f} s wall")
        return watch
    finally:
        conn.close()


def _observe(watch: Watch, msg: Any, store: MissionStore, was_held: bool) -> bool:
    kind = msg.get_type()
    if hasattr(msg, "time_boot_ms") and msg.get_srcComponent() == 1:
        watch.last_boot_ms = max(watch.last_boot_ms, int(msg.time_boot_ms))
    if kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
        armed = bool(msg.base_mode & 128)
        if armed and watch.armed_at is None:
            watch.armed_at, watch.boot_ms_at_arm = time.time(), watch.last_boot_ms
        if not armed and watch.armed_at is not None and watch.flight_s > 5.0:
            watch.disarmed = True
        if msg.custom_mode == COPTER_AUTO and was_held:
            watch.resumed_at.append(time.time())
        return msg.custom_mode == COPTER_BRAKE or (was_held and msg.custom_mode != COPTER_AUTO)
    if kind == "MISSION_ITEM_REACHED":
        record = store.get(1)
        if record is not None and 0 <= msg.seq < record.item_count:
            waypoint = record.waypoint_of_row[msg.seq]
            if waypoint is not None and waypoint not in watch.reached:
                watch.reached.append(waypoint)
    elif kind == "GLOBAL_POSITION_INT":
        watch.position_lla = (msg.lat * 1e-7, msg.lon * 1e-7, msg.alt * 1e-3)
    elif kind == "STATUSTEXT":
        watch.texts.append(f"{MAV_SEVERITY[min(msg.severity, 7)]} {msg.text}")
    return was_held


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
