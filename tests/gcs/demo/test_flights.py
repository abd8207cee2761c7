"""The demo's records: each flight's line, and the replanned mission's waypoints."""

from __future__ import annotations

import json
from pathlib import Path

from gcs.demo.flights import planned_waypoints, run_record
from missions.scenario import Scenario


def test_run_record_counts_reward_of_waypoints_reached(default_scenario: Scenario) -> None:
    """Originals earn 5, alternates 1; a failed flight has no margin."""
    original = default_scenario.waypoint_ids[0]
    rec = run_record(default_scenario, {"result": "failed", "flight_left_s": 99.0,
                                        "waypoints": [original, "W05"]},
                     replanning=True, latency=[0.3])
    assert rec["reward"] == 6.0 and rec["margin_s"] == 0.0 and rec["replan_latency_s"] == 0.3


def test_planned_waypoints_come_from_the_replan_record(tmp_path: Path) -> None:
    """The daemon's record of the replanned mission gives the plan's waypoints in order."""
    (tmp_path / "vehicle-1.json").write_text(json.dumps(
        {"kind": "replan", "waypoint_of_row": ["W09", None, "W05", "W05", None]}))
    assert planned_waypoints(tmp_path) == ["W09", "W05"]
