"""Reading the simulator's truth log back for the demo's figure."""

from __future__ import annotations

import json
from pathlib import Path

from gcs.demo.figure import read_flight


def _log(path: Path) -> Path:
    recs = [{"t_s": 0.0, "flight_s": 0.0, "east_m": 16.0, "north_m": 186.0, "mode": "hold"},
            {"t_s": 50.0, "flight_s": 10.0, "east_m": 20.0, "north_m": 150.0, "mode": "mission"},
            {"t_s": 260.0, "flight_s": 210.0, "east_m": 73.0, "north_m": 42.0, "mode": "hold"},
            {"outcome": {"result": "landed_at_base", "flight_left_s": 300.0,
                         "waypoints": ["W53", "W05"], "east_m": 16.0, "north_m": 186.0}}]
    path.write_text("\n".join(json.dumps(r) for r in recs) + "\n")
    return path


def test_the_replan_hold_is_the_first_airborne_hold_after_the_fault(tmp_path: Path) -> None:
    """The disarmed vehicle 'holds' on the ground at boot; the replan hold is the airborne one."""
    flight = read_flight(_log(tmp_path / "t.jsonl"))
    assert flight.first_airborne_in("HOLD", after_flight_s=207.0) == 2
    assert flight.outcome["result"] == "landed_at_base"
