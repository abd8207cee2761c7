"""Starting the user's ArduCopter SITL: finding it, and the vehicle described to it."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from gcs.cli import main
from gcs.sitl.autopilot import (
    SitlError,
    ardupilot,
    base_lla,
    fault_params,
    find_binary,
    frame_model,
    sitl_scenario,
    vehicle_params,
)
from missions.loader import load_scenario
from missions.performance import level_power_w


def test_no_binary_names_the_flag_and_the_variable() -> None:
    with pytest.raises(SitlError) as err:
        find_binary(None, env={})
    assert "--sitl-binary" in str(err.value) and "ARDUPILOT_SITL" in str(err.value)


def test_a_file_that_is_not_executable_is_refused(tmp_path: Path) -> None:
    plain = tmp_path / "arducopter"
    plain.write_text("")
    with pytest.raises(SitlError, match="not an executable"):
        find_binary(plain)


def test_gcs_demo_sitl_without_a_binary_exits_2(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.delenv("ARDUPILOT_SITL", raising=False)
    assert main(["demo", "--sitl", "ardupilot", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--sitl-binary" in err and "ARDUPILOT_SITL" in err and "Traceback" not in err


def test_the_frame_carries_the_scenario_pack_and_mass() -> None:
    """4S4P of 2.2 Ah: 16.8 V full, 8.8 Ah."""
    scenario = load_scenario("default")
    frame = frame_model(scenario)
    assert frame["maxVoltage"] == pytest.approx(16.8) and frame["battCapacityAh"] == 8.8
    assert frame["mass"] == scenario.vehicle.planner_params.mass_kg


def test_the_sitl_scenario_models_the_sitl_vehicle(tmp_path: Path) -> None:
    """Planner and agent fly ArduCopter SITL's measured draw: 188 W hovering, 191 W at 6 m/s;
    everything else is the scenario's."""
    scenario = load_scenario("default")
    sitl = load_scenario(str(sitl_scenario(scenario, tmp_path / "s.yaml")))
    params = sitl.vehicle.planner_params
    assert float(level_power_w(0.0, params)) == pytest.approx(188.0, abs=0.5)
    assert float(level_power_w(6.0, params)) == pytest.approx(191.0, abs=0.5)
    assert sitl.waypoint_ids == scenario.waypoint_ids and sitl.fault == scenario.fault
    assert sitl.vehicle.battery == scenario.vehicle.battery


def test_the_parameters_set_the_model_cruise_speed_in_cm_s() -> None:
    text = vehicle_params(load_scenario("default"))
    assert "WPNAV_SPEED 600\n" in text and "BATT_CAPACITY 8800\n" in text


def test_the_vehicle_starts_at_the_base_not_the_map_origin() -> None:
    """default's base is 186 m north and 16 m east of the origin."""
    scenario = load_scenario("default")
    lat, lon, alt = base_lla(scenario)
    origin = scenario.environment.origin
    north_m = (lat - origin.lat_deg) * math.pi / 180 * 6_378_137
    assert north_m == pytest.approx(186.0, abs=1.0) and lon > origin.lon_deg
    assert alt == pytest.approx(origin.alt_amsl_m, abs=0.01)  # ENU up is not quite AMSL


def test_a_series_cell_loss_rests_the_pack_at_3_7_v_per_cell() -> None:
    """default's 4S pack: SIM_BATT_VOLTAGE 14.8 re-bases ArduPilot's simulated charge on it."""
    (param,) = fault_params(load_scenario("default"))
    assert (param.name, param.value, param.integer) == ("SIM_BATT_VOLTAGE", pytest.approx(14.8),
                                                        False)


def test_a_fault_without_a_sitl_parameter_is_refused_before_the_sitl_starts(
        tmp_path: Path) -> None:
    """city's parasitic load: refused, naming the fault, and no process is started (the binary
    named here does not exist)."""
    scenario = load_scenario("city")
    with pytest.raises(SitlError, match="parasitic_load"), \
            ardupilot(tmp_path / "arducopter", tmp_path / "run", scenario, speedup=1.0):
        pass
    assert not (tmp_path / "run").exists()
