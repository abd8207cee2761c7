"""Scenario and environment loading: every malformed input is refused naming file and field."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from missions.errors import InputBoundError, ScenarioError
from missions.loader import DATA_DIR, load_environment, load_scenario, scenario_names

ENV = DATA_DIR / "environments" / "urban.yaml"


def test_shipped_scenarios_load() -> None:
    """default, figure5 and harder are shipped and load."""
    assert {"default", "figure5", "harder"} <= set(scenario_names())
    for name in scenario_names():
        assert load_scenario(name).name == name


def test_default_environment_is_at_the_papers_scale() -> None:
    """56,000 m^2, 53 waypoints, a base, at least 3 trajectories of 12 waypoints."""
    env = load_environment(ENV)
    assert env.area_m2 == pytest.approx(56_000.0)
    assert len(env.waypoints) == 53
    assert len(env.trajectories) >= 3
    assert all(len(t) == 12 for t in env.trajectories.values())
    assert len(env.obstacles()) >= 8


def test_default_scenario_flies_counter_clockwise() -> None:
    """The default scenario's waypoint order winds counter-clockwise, figure5 clockwise."""
    from missions.loader import _is_ccw

    d, f = load_scenario("default"), load_scenario("figure5")
    assert _is_ccw(d.environment, d.waypoint_ids)
    assert not _is_ccw(f.environment, f.waypoint_ids)


def _write_scenario(tmp_path: Path, mutate: dict) -> Path:
    doc = yaml.safe_load((DATA_DIR / "scenarios" / "default.yaml").read_text())
    doc["environment"] = str(ENV)
    for dotted, value in mutate.items():
        node = doc
        *parents, leaf = dotted.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        if value is ...:
            del node[leaf]
        else:
            node[leaf] = value
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


BAD_SCENARIOS = [
    ({"kind": "mission"}, "kind"),
    ({"vehicle.past_flights": -3}, "vehicle.past_flights"),
    ({"vehicle.battery.series_cells": "four"}, "vehicle.battery.series_cells"),
    ({"trajectory": "loop_z"}, "trajectory"),
    ({"wind.force_n": float("nan")}, "wind.force_n"),
    ({"fault.type": "engine_fire"}, "fault.type"),
    ({"fault.magnitude": 3}, "fault.magnitude"),
    ({"replanning.cutoff_m": -1}, "replanning.cutoff_m"),
    ({"replanning.gcs_margin_frac": 0.01}, "replanning.gcs_margin_frac"),
    ({"replanning.cutof_m": 20}, "replanning.cutof_m"),
    ({"replan_point.limits.energy_wh": ...}, "replan_point.limits.energy_wh"),
    ({"replan_point.east_m": 200.0, "replan_point.north_m": 165.0}, "replan_point.east_m"),
    ({"vehicle.planner.cruise_speed_m_s": 0.0}, "vehicle.planner.cruise_speed_m_s"),
    ({"vehicle.planner.cruise_speed_m_s": 14.0}, "vehicle.planner"),  # above max_speed_m_s
    ({"vehicle.planner.cruise_speed_m_s": -1e308}, "vehicle.planner.cruise_speed_m_s"),
    ({"vehicle.battery.cell_capacity_ah": 1e308}, "vehicle.battery.cell_capacity_ah"),
    ({"fault.onset_s": 1e9}, "fault.onset_s"),
    ({"replanning.reward_original": 1e308}, "replanning.reward_original"),
    ({"replanning.cutoff_m": 1e12}, "replanning.cutoff_m"),
    ({"replanning.keep_originals_minus": 10**20}, "replanning.keep_originals_minus"),
    ({"replan_point.alt_m": 1e308}, "replan_point.alt_m"),
    ({"replan_point.elapsed_s": 1e300}, "replan_point.elapsed_s"),
    ({"replan_point.east_m": 1e12}, "replan_point.east_m"),
    ({"replan_point.north_m": -201.0}, "replan_point.north_m"),
    ({"replan_point.limits.distance_m": 1e308}, "replan_point.limits.distance_m"),
    ({"replan_point.limits.time_s": 1e9}, "replan_point.limits.time_s"),
    ({"replan_point.limits.energy_wh": 1e308}, "replan_point.limits.energy_wh"),
    ({"environment": "nowhere.yaml"}, "environment"),
]


@pytest.mark.parametrize(("mutation", "field"), BAD_SCENARIOS)
def test_bad_scenario_is_refused_naming_the_field(tmp_path: Path, mutation: dict, field: str
                                                   ) -> None:
    """Each kind of bad scenario input raises ScenarioError naming the file and the field."""
    path = _write_scenario(tmp_path, mutation)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    assert exc.value.field == field
    assert str(path) in str(exc.value)


def _write_env(tmp_path: Path, mutate) -> Path:  # type: ignore[no-untyped-def]
    doc = yaml.safe_load(ENV.read_text())
    mutate(doc)
    path = tmp_path / "env.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


BAD_ENVS = [
    (lambda d: d["waypoints"][4].update(id="W01"), "waypoints"),
    (lambda d: d["waypoints"][0].update(east_m=900.0), "waypoints[0]"),
    (lambda d: d["buildings"][0].update(footprint_enu_m=[[0, 0], [1, 1]]),
     "buildings[0].footprint_enu_m"),
    (lambda d: d["buildings"][0].update(footprint_enu_m=[[0, 0], [10, 0], [2, 2], [0, 10]]),
     "buildings[0].footprint_enu_m"),
    (lambda d: d["buildings"][1].update(height_m=0), "buildings[1].height_m"),
    (lambda d: d["trajectories"].update(loop_a=["W01", "W99"]), "trajectories.loop_a[1]"),
    (lambda d: d["origin"].update(lat_deg=123.0), "origin.lat_deg"),
    (lambda d: d.pop("base"), "base"),
    (lambda d: d["area"].update(east_max_m=1e12), "area.east_max_m"),
    (lambda d: d["waypoints"][0].update(alt_m=1e308), "waypoints[0].alt_m"),
    (lambda d: d["waypoints"][0].update(dwell_s=-1.0), "waypoints[0].dwell_s"),
    (lambda d: d["buildings"][0].update(footprint_enu_m=[[1e12, 0], [1e12 + 5, 0], [1e12, 5]]),
     "buildings[0].footprint_enu_m"),
    (lambda d: d["buildings"][0].update(footprint_enu_m=[[0, 0], [5, "x"], [0, 5]]),
     "buildings[0].footprint_enu_m"),
    (lambda d: d.update(waypoints=d["waypoints"] * 2), "waypoints"),
    (lambda d: d.update(buildings=d["buildings"] * 3), "buildings"),
    (lambda d: d["buildings"][0].update(footprint_enu_m=[
        [30 + 5 * math.cos(k / 1.6), 30 + 5 * math.sin(k / 1.6)] for k in range(10)]),
     "buildings[0].footprint_enu_m"),
    (lambda d: d["trajectories"].update(loop_a=[["W01"]]), "trajectories.loop_a[0]"),
]


@pytest.mark.parametrize(("mutate", "field"), BAD_ENVS)
def test_bad_environment_is_refused_naming_the_field(tmp_path: Path, mutate, field: str) -> None:  # type: ignore[no-untyped-def]
    """Each kind of bad environment input raises ScenarioError naming the field."""
    path = _write_env(tmp_path, mutate)
    with pytest.raises(ScenarioError) as exc:
        load_environment(path)
    assert exc.value.field == field


def test_waypoint_inside_obstacle_is_refused(tmp_path: Path) -> None:
    """A waypoint moved into a building is refused naming that waypoint."""
    doc = yaml.safe_load(ENV.read_text())
    tall = next(b for b in doc["buildings"] if b["height_m"] > 40)
    cx = sum(p[0] for p in tall["footprint_enu_m"]) / 4
    cy = sum(p[1] for p in tall["footprint_enu_m"]) / 4
    doc["waypoints"][7].update(east_m=cx, north_m=cy)
    path = tmp_path / "env.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ScenarioError, match="inside an inflated obstacle"):
        load_environment(path)


def test_invalid_yaml_names_the_line(tmp_path: Path) -> None:
    """Broken YAML syntax is refused with the line number."""
    path = tmp_path / "broken.yaml"
    path.write_text("kind: scenario\nname: [unclosed\n")
    with pytest.raises(ScenarioError, match="line"):
        load_scenario(path)


def test_unknown_scenario_name_lists_the_shipped_ones() -> None:
    """An unknown scenario name says which names exist."""
    with pytest.raises(ScenarioError, match="default"):
        load_scenario("no_such_scenario")


def test_a_pack_without_a_cutoff_gets_the_cells_floor(tmp_path: Path) -> None:
    """Leaving cell_cutoff_v out gives 2.5 V, the floor the shipped scenarios state."""
    path = _write_scenario(tmp_path, {"vehicle.battery.cell_cutoff_v": ...})
    assert load_scenario(str(path)).vehicle.battery.cell_cutoff_v == 2.5


def test_an_environment_that_is_a_device_is_refused(tmp_path: Path) -> None:
    """``environment: /dev/zero`` is refused at once instead of read until memory runs out."""
    path = _write_scenario(tmp_path, {"environment": "/dev/zero"})
    with pytest.raises(ScenarioError, match=r"environment: is not a regular file.*/dev/zero"):
        load_scenario(path)


def test_a_scenario_integer_past_the_digit_bound_names_line_and_field(tmp_path: Path) -> None:
    """A 401-digit integer is refused before it is converted (no OverflowError)."""
    path = _write_scenario(tmp_path, {})
    text = path.read_text().replace("past_flights: 65", "past_flights: " + "1" * 401)
    path.write_text(text)
    with pytest.raises(InputBoundError, match=r"vehicle\.past_flights: an integer may have"):
        load_scenario(path)


def test_a_scenario_nested_ten_thousand_deep_is_refused(tmp_path: Path) -> None:
    """Deep nesting is refused without a RecursionError."""
    path = _write_scenario(tmp_path, {})
    path.write_text(path.read_text() + "extra: " + "[" * 10_000 + "]" * 10_000 + "\n")
    with pytest.raises(InputBoundError, match="nested deeper than 64"):
        load_scenario(path)
