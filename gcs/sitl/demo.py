"""`gcs demo --sitl ardupilot|px4`: the demo's two flights beside a SITL autopilot, one after the
other (ArduCopter SITL, or PX4 SITL with its simulator SIH).

Each flight gets a fresh SITL (its own scratch folder under ``OUT/sitl-*``) so both start from a
full pack at the base. The JSON has the loopback demo's shape: ``runs[]`` with replanning,
outcome, margin_s, reward, waypoints_reached and replan_latency_s. Beside an autopilot the
outcome comes from what it reports (disarmed on the ground within 5 m of base, or not) and
``margin_s`` is the flight time the agent last estimated the pack had left.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from gcs.demo.processes import DemoError, processes
from gcs.sitl.autopilot import SitlError, ardupilot, find_binary, sitl_scenario
from gcs.sitl.flight import fly
from gcs.sitl.px4 import px4
from gcs.sitl.setup import VEHICLE_NAMES
from missions.scenario import Scenario

WALL_PER_VEHICLE_S = 2400.0  # vehicle seconds a flight may take, at most
LAUNCHERS = {"ardupilot": ardupilot, "px4": px4}


def run_sitl_demo(scenario: Scenario, *, autopilot: str, binary: Path | None, speedup: float,
                  out: Path, console: object) -> dict[str, object]:
    """Both flights; raises SitlError (set-up) or DemoError (a flight went wrong)."""
    if autopilot not in LAUNCHERS:
        raise SitlError(f"--sitl {autopilot}: one of {', '.join(LAUNCHERS)}")
    path = find_binary(binary, autopilot=autopilot)
    from missions.loader import load_scenario

    vehicle, launch = VEHICLE_NAMES[autopilot], LAUNCHERS[autopilot]
    scenario = load_scenario(str(sitl_scenario(
        scenario, out / f"scenario-{vehicle}-sitl.yaml", vehicle_name=vehicle,
        calm=autopilot == "px4")))  # SIH simulates no wind
    runs, t0 = [], time.monotonic()
    for replanning in (False, True):
        name = "with" if replanning else "without"
        workdir = out / f"sitl-{name}"
        logs = workdir / "logs"
        logs.mkdir(parents=True, exist_ok=True)
        console.print(f"{autopilot} SITL, {name} replanning (speed-up {speedup:g}x, "  # type: ignore[attr-defined]
                      f"logs in {logs})")
        with launch(path, workdir, scenario, speedup=speedup) as sitl, processes(logs) as group:
            runs.append(fly(sitl, scenario, group, replanning=replanning, speedup=speedup,
                            wall_limit_s=WALL_PER_VEHICLE_S / speedup + 120.0))
    return {"scenario": scenario.name, "autopilot": autopilot, "binary": str(path),
            "speedup": speedup, "wall_s": round(time.monotonic() - t0, 1), "runs": runs}


def write(doc: dict[str, object], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=1))


__all__ = ["DemoError", "SitlError", "run_sitl_demo", "write"]
