"""missions.report: the dwell summary `missions show` and `gcs demo --one-shot` print."""

from __future__ import annotations

import dataclasses

from missions.loader import load_scenario
from missions.report import dwell_summary


def test_the_dwell_summary_sums_each_waypoints_own_dwell() -> None:
    """default: 12 waypoints holding 20..145 s, 1050 s in all, none at the 85 s default."""
    s = dwell_summary(load_scenario("default"))
    assert (s.waypoints, s.total_s, s.min_s, s.max_s, s.defaulted) == (12, 1050.0, 20.0, 145.0, 0)
    assert s.describe() == "dwell 1050 s over 12 waypoints (20-145 s each)"


def test_a_waypoint_without_a_dwell_holds_the_default_and_is_named() -> None:
    scenario = load_scenario("default")
    env = scenario.environment
    first = scenario.waypoint_ids[0]
    waypoints = tuple(dataclasses.replace(w, dwell_s=None) if w.id == first else w
                      for w in env.waypoints)
    view = dataclasses.replace(scenario, environment=dataclasses.replace(env, waypoints=waypoints))
    s = dwell_summary(view)
    own = env.dwell_s(first, 0.0)
    assert s.defaulted == 1 and s.total_s == 1050.0 - own + scenario.replanning.dwell_s
    assert "1 at the default 85 s" in s.describe()
