"""The demo's two flights on loopback, without and with replanning, and the record of each."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from gcs.demo.figure import figure4, read_flight
from gcs.demo.processes import (
    processes,
    read_outcome,
    replan_latencies,
    run_key,
    wait_exit,
    with_replanning,
    without_replanning,
)


def fly_both(scenario: Any, *, scenario_ref: str, out: Path, speedup: float, seed: int,
             plot: Path | None, diag: Any) -> dict[str, object]:
    """Both flights, as processes on loopback; the demo's record. Raises DemoError.

    ``scenario_ref`` is the scenario as the processes are given it (a shipped name or a YAML
    file), ``scenario`` the same loaded; ``diag`` prints progress (a rich Console)."""
    logs = out / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    for stale in ("gcs/vehicle-1.json",):
        (out / stale).unlink(missing_ok=True)
    budget_s = 1500.0 / speedup + 90.0
    t0 = time.monotonic()
    with run_key() as key, processes(logs) as group:
        diag.print(f"starting: simulator x2, onboard agent, GCS daemon (speed-up "
                   f"{speedup:g}x, signed with a key made for this run, logs in {logs})",
                   markup=False)
        sim_a, files_a = without_replanning(group, scenario=scenario_ref, out=out,
                                            speedup=speedup, seed=seed, key=key)
        sim_b, files_b = with_replanning(group, scenario=scenario_ref, out=out,
                                         speedup=speedup, seed=seed, log_dir=logs,
                                         key=key)
        diag.print("both vehicles flying; waiting for them to land or fail")
        wait_exit(sim_a, budget_s)
        wait_exit(sim_b, budget_s)
    runs = [
        run_record(scenario, read_outcome(files_a.outcome), replanning=False, latency=[]),
        run_record(scenario, read_outcome(files_b.outcome), replanning=True,
                   latency=replan_latencies(files_b.gcs_log)),
    ]
    plan = planned_waypoints(out / "gcs")
    figure = figure4(scenario, without=read_flight(files_a.truth_log),
                     with_replan=read_flight(files_b.truth_log), plan_waypoints=plan,
                     path=plot or out / "figure4.png")
    return {"scenario": scenario.name, "speedup": speedup, "seed": seed,
            "wall_s": time.monotonic() - t0, "planned_waypoints": plan, "runs": runs,
            "figure": str(figure)}


def _reward(scenario: object, waypoints: list[str]) -> float:
    originals = set(scenario.waypoint_ids)  # type: ignore[attr-defined]
    r = scenario.replanning  # type: ignore[attr-defined]
    return sum(r.reward_original if w in originals else r.reward_alternate for w in waypoints)


def run_record(scenario: object, outcome: dict[str, object], *, replanning: bool,
               latency: list[float]) -> dict[str, object]:
    """One flight's line of the demo's record, from the simulator's outcome (``latency``: the
    daemon's replan latencies, seconds)."""
    result = str(outcome["result"])
    reached = [str(w) for w in outcome.get("waypoints", [])]  # type: ignore[union-attr]
    rec: dict[str, object] = {
        "replanning": replanning, "outcome": result,
        "margin_s": 0.0 if result == "failed" else float(outcome.get("flight_left_s", 0.0)),
        "reward": _reward(scenario, reached), "waypoints_reached": reached,
        "reason": outcome.get("reason"), "distance_to_base_m": outcome.get("distance_to_base_m"),
        "flight_time_s": outcome.get("flight_time_s"),
    }
    if replanning:
        rec["replan_latency_s"] = latency[0] if latency else None
        rec["replans"] = len(latency)
    return rec


def planned_waypoints(state_dir: Path) -> list[str] | None:
    """The replanned mission's waypoints in order, from the daemon's record of vehicle 1 (None
    when it holds no replan)."""
    path = state_dir / "vehicle-1.json"
    if not path.exists():
        return None
    rec = json.loads(path.read_text())
    if rec.get("kind") != "replan":
        return None
    seen: list[str] = []
    for w in rec["waypoint_of_row"]:
        if w is not None and w not in seen:
            seen.append(w)
    return seen
