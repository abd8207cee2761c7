"""The truth log's JSON lines and the outcome record."""

from __future__ import annotations

import io
import json

from missions.scenario import Scenario
from mavlink_sim.headless import autostart, fly, new_vehicle
from mavlink_sim.truth_log import TruthLog


class _Keep(io.StringIO):
    def close(self) -> None:  # keep the text readable after the log closes its stream
        self.closed_by_log = True


def test_log_has_periodic_states_events_and_the_outcome(default_scenario: Scenario) -> None:
    """One line a second, event lines, and the outcome record last; every line is JSON."""
    v = new_vehicle(default_scenario, seed=0)
    buf = _Keep()
    log = TruthLog(buf, period_s=1.0)
    autostart(v, default_scenario)
    fly(v, until_s=60.0, log=log)
    log.write_outcome(v.outcome())
    log.close()
    records = [json.loads(line) for line in buf.getvalue().splitlines()]
    states = [r for r in records if "t_s" in r]
    assert 55 <= len(states) <= 90
    assert {"east_m", "lat_deg", "soc", "voltage_v", "power_w", "mode"} <= set(states[0])
    kinds = {e["kind"] for r in states for e in r["events"]}
    assert {"takeoff", "reached"} <= kinds
    assert records[-1]["outcome"]["result"] == "not_finished"


def test_log_without_a_stream_writes_nothing(default_scenario: Scenario) -> None:
    """A log with no file is a no-op."""
    log = TruthLog(None)
    log.observe(new_vehicle(default_scenario, seed=0))
    assert log.lines == 0
