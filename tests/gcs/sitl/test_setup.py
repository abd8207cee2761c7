"""`gcs sitl-setup`: the files to fly a scenario beside a SITL by hand are the ones the demo's
launchers derive from the scenario with the SITL vehicle's model."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from gcs.cli import main
from gcs.sitl import autopilot as ardupilot_vehicle
from gcs.sitl import px4 as px4_vehicle
from gcs.sitl.autopilot import base_lla, sitl_scenario
from gcs.sitl.setup import write_setup
from missions.loader import load_scenario


def _flown(tmp_path: Path, *, calm: bool) -> object:
    return load_scenario(str(sitl_scenario(load_scenario("default"), tmp_path / "ref.yaml",
                                           calm=calm)))


def test_ardupilot_frame_is_the_scenario_vehicle(tmp_path: Path) -> None:
    setup = write_setup(load_scenario("default"), autopilot="ardupilot", folder=tmp_path / "ap")
    frame = json.loads(setup.files["frame"].read_text())
    assert frame == ardupilot_vehicle.frame_model(_flown(tmp_path, calm=False))  # type: ignore[arg-type]


def test_ardupilot_parameters_are_the_launchers(tmp_path: Path) -> None:
    setup = write_setup(load_scenario("default"), autopilot="ardupilot", folder=tmp_path / "ap")
    want = ardupilot_vehicle.vehicle_params(_flown(tmp_path, calm=False))  # type: ignore[arg-type]
    assert setup.files["vehicle"].read_text() == want


def test_px4_fault_is_derived_from_the_sitl_model_not_the_shipped_one(tmp_path: Path) -> None:
    """The fault's sag follows the hover draw: the SITL model's (188 W), as the demo flies."""
    setup = write_setup(load_scenario("default"), autopilot="px4", folder=tmp_path / "px4")
    want = px4_vehicle.fault_params(_flown(tmp_path, calm=True))  # type: ignore[arg-type]
    shipped = px4_vehicle.fault_params(load_scenario("default"))
    assert setup.fault == want and setup.fault != shipped
    assert "BAT1_V_CHARGED 3.62\n" in setup.files["fault"].read_text()


def test_px4_scenario_is_calm(tmp_path: Path) -> None:
    setup = write_setup(load_scenario("default"), autopilot="px4", folder=tmp_path / "px4")
    assert load_scenario(str(setup.files["scenario"])).wind.force_n == 0.0


def test_px4_agent_waits_the_same_wall_time_at_any_speedup(tmp_path: Path) -> None:
    setup = write_setup(load_scenario("default"), autopilot="px4", folder=tmp_path / "px4",
                        speedup=3.0)
    assert "plan_timeout_s: 90\n" in setup.files["agent"].read_text()


def test_home_is_the_scenario_base(tmp_path: Path) -> None:
    setup = write_setup(load_scenario("default"), autopilot="ardupilot", folder=tmp_path)
    assert setup.home_lla == base_lla(load_scenario("default"))


def test_cli_prints_the_files_and_the_fault(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sitl-setup", "ardupilot", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "frame.json" in out and "vehicle.parm" in out and "scenario.yaml" in out
    assert "fault at 207 s after take-off: SIM_BATT_VOLTAGE 14.8" in out


def test_cli_json_on_stdout_is_one_object(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sitl-setup", "px4", "--out", str(tmp_path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["autopilot"] == "px4" and doc["fault"]["BAT1_N_CELLS"] == "3"


def test_a_fault_the_sitl_cannot_inject_exits_2_naming_it_and_writes_nothing(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "harder"
    assert main(["sitl-setup", "ardupilot", "--scenario", "harder", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "gcs sitl-setup: error:" in err and "parasitic_load" in err and "harder.yaml" in err
    assert not out.exists()


def test_a_folder_that_cannot_be_made_exits_2_naming_it(tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["sitl-setup", "px4", "--out", str(blocker / "sub")]) == 2
    assert str(blocker / "sub") in capsys.readouterr().err
