"""The pre-departure mission: rows, the waypoint of each row, and the per-leg budgets."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs.services.original import mission_from_file, prepare
from missions.commands import MavCmd
from missions.formats import Format, PlanDocument, dumps
from missions.items import Flavour
from missions.plan_items import original_mission
from missions.scenario import Scenario
from missions.trajectory import mission_estimate


def test_every_original_waypoint_owns_one_row_in_order(default_scenario: Scenario) -> None:
    """waypoint_of_row lists the trajectory's waypoints in flying order, once each."""
    p = prepare(original_mission(default_scenario), default_scenario, Flavour.PX4)
    assert tuple(w for w in p.waypoint_of_row if w) == default_scenario.waypoint_ids
    assert p.rows[0].command == MavCmd.NAV_TAKEOFF and p.rows[-1].command == MavCmd.NAV_LAND


def test_leg_budgets_add_up_to_the_mission_estimate(default_scenario: Scenario) -> None:
    """Per-row legs use the same model as mission_estimate: totals agree within 2 %
    (the take-off climb is costed vertical-first per row)."""
    p = prepare(original_mission(default_scenario), default_scenario, Flavour.PX4)
    est = mission_estimate(default_scenario)
    assert len(p.leg_time_s) == len(p.rows)
    assert sum(p.leg_time_s) == pytest.approx(est.time_s, rel=0.02)
    assert sum(p.leg_energy_wh) == pytest.approx(est.energy_wh, rel=0.02)


def test_ardupilot_home_row_has_an_empty_leg(default_scenario: Scenario) -> None:
    """ArduPilot's seq 0 is home: no flight, no dwell; the legs after it are PX4's."""
    px4 = prepare(original_mission(default_scenario), default_scenario, Flavour.PX4)
    apm = prepare(original_mission(default_scenario), default_scenario, Flavour.ARDUPILOT)
    assert apm.leg_time_s[0] == pytest.approx(0.0, abs=0.01)  # degE7 rounding: millimetres
    assert apm.waypoint_of_row[0] is None
    assert apm.leg_time_s[1:] == pytest.approx(px4.leg_time_s, abs=0.01)
    assert apm.waypoint_of_row[1:] == px4.waypoint_of_row


def test_a_mission_file_maps_its_items_to_waypoints(default_scenario: Scenario,
                                                    tmp_path: Path) -> None:
    """Items of a .plan file lying on environment waypoints are recognised as those waypoints."""
    planned = original_mission(default_scenario)
    path = tmp_path / "original.plan"
    path.write_text(dumps(PlanDocument(mission=planned.mission), Format.PLAN), encoding="utf-8")
    back = mission_from_file(path, default_scenario.environment)
    assert back.waypoint_of_item == planned.waypoint_of_item


def test_a_mission_file_far_outside_the_area_is_refused(default_scenario: Scenario,
                                                        tmp_path: Path) -> None:
    """An item 1 km beyond the environment's area cannot be costed there: refused naming it."""
    import dataclasses

    from missions.errors import MissionFormatError

    planned = original_mission(default_scenario)
    items = list(planned.mission.items)
    items[1] = dataclasses.replace(items[1], x=items[1].x + 0.01)  # ~1.1 km north
    path = tmp_path / "far.plan"
    mission = dataclasses.replace(planned.mission, items=tuple(items))
    path.write_text(dumps(PlanDocument(mission=mission), Format.PLAN), encoding="utf-8")
    with pytest.raises(MissionFormatError, match=r"items\[1\]: lies more than 200 m outside"):
        mission_from_file(path, default_scenario.environment)


def test_a_mission_file_with_problems_is_refused(default_scenario: Scenario,
                                                 tmp_path: Path) -> None:
    """An altitude of 1e308 m is the file's problem, refused before any row is built."""
    import dataclasses

    from missions.errors import MissionFormatError

    planned = original_mission(default_scenario)
    items = list(planned.mission.items)
    items[1] = dataclasses.replace(items[1], z=1e308)
    path = tmp_path / "high.plan"
    mission = dataclasses.replace(planned.mission, items=tuple(items))
    path.write_text(dumps(PlanDocument(mission=mission), Format.PLAN), encoding="utf-8")
    with pytest.raises(MissionFormatError, match="altitude must be within"):
        mission_from_file(path, default_scenario.environment)
