"""Starting the user's PX4 SITL (SIH): finding it, the vehicle and pack described to it, and the
fault as PX4's battery simulator can have it."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

from gcs.cli import main
from gcs.sitl.autopilot import SitlError, find_binary, sitl_scenario
from gcs.sitl.link import param_wire_value
from gcs.sitl.px4 import (
    PX4_SIH_BATTERY, ParamSet, agent_settings, fault_params, vehicle_params,
)
from missions.loader import load_scenario
from missions.performance import level_power_w
from missions.scenario import Scenario


def test_no_binary_names_the_flag_and_the_px4_variable() -> None:
    with pytest.raises(SitlError) as err:
        find_binary(None, autopilot="px4", env={})
    assert "--sitl-binary" in str(err.value) and "PX4_SITL" in str(err.value)


def test_gcs_demo_sitl_px4_without_a_binary_exits_2(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.delenv("PX4_SITL", raising=False)
    assert main(["demo", "--sitl", "px4", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--sitl-binary" in err and "PX4_SITL" in err and "Traceback" not in err


def _named(params: tuple[ParamSet, ...]) -> dict[str, float]:
    return {p.name: p.value for p in params}


def test_the_pack_is_the_scenarios_four_cells_of_8800_mah() -> None:
    got = _named(vehicle_params(load_scenario("default")))
    assert got["BAT1_N_CELLS"] == 4 and got["BAT1_CAPACITY"] == 8800
    assert got["SIM_BAT_MIN_PCT"] == 0.0  # drains to empty, not to PX4's default 50 %


def test_the_vehicle_starts_at_the_scenarios_altitude_and_cruise_speed() -> None:
    got = _named(vehicle_params(load_scenario("default")))
    assert got["SIH_LOC_H0"] == pytest.approx(488.0, abs=0.01)
    assert got["MPC_XY_CRUISE"] == 6.0


def test_a_series_cell_loss_is_a_cell_fewer_draining_faster(tmp_path: Path) -> None:
    """4S losing one: 3 cells, and the drain time shortened to three quarters."""
    got = _named(fault_params(_flat_default(tmp_path)))
    assert got["BAT1_N_CELLS"] == 3
    assert got["SIM_BAT_DRAIN"] == pytest.approx(PX4_SIH_BATTERY["drain_s"] * 0.75)


def test_after_a_cell_loss_each_cell_sags_by_the_higher_currents_drop(tmp_path: Path) -> None:
    """188 W over 3 instead of 4 cells of 3.435 V: 4.56 A more through 0.123 ohm / 4 cells."""
    got = _named(fault_params(_flat_default(tmp_path)))
    sag_v = PX4_SIH_BATTERY["v_charged"] - got["BAT1_V_CHARGED"]
    assert sag_v == pytest.approx(0.14, abs=0.005)
    assert PX4_SIH_BATTERY["v_empty"] - got["BAT1_V_EMPTY"] == pytest.approx(sag_v, abs=1e-3)


def test_the_agent_waits_for_a_plan_as_long_in_wall_time_at_any_speed_up() -> None:
    assert "plan_timeout_s: 90" in agent_settings(3.0)
    assert "voltage_noise_v: 0.05" in agent_settings(3.0)


def _flat_default(tmp_path: Path) -> Scenario:
    path = tmp_path / "s.yaml"
    return load_scenario(str(sitl_scenario(load_scenario("default"), path, calm=True)))


def test_an_integer_parameter_travels_as_its_bytes() -> None:
    wire = param_wire_value(ParamSet(name="BAT1_N_CELLS", value=3, integer=True))
    assert struct.unpack("<i", struct.pack("<f", wire))[0] == 3


def test_the_sih_scenario_is_calm(tmp_path: Path) -> None:
    """SIH simulates no wind: planner and agent are told none."""
    sitl = load_scenario(str(sitl_scenario(load_scenario("default"), tmp_path / "s.yaml",
                                           vehicle_name="px4-sih", calm=True)))
    assert sitl.wind.force_n == 0.0 and sitl.name == "default-px4-sih-sitl"


def test_the_simulated_line_is_the_agents_cell_model_at_the_hover_draw(tmp_path: Path) -> None:
    """PX4_SIH_BATTERY re-derived: the agent's cell model discharging the 4S4P pack at the
    flat model's hover power, to the cut-off; a line through its first 80 % (least squares)."""
    from onboard.estimators.cell_model import NEW_CELL, ocv_v, series_resistance_factor

    scenario = load_scenario(str(sitl_scenario(load_scenario("default"), tmp_path / "s.yaml")))
    power_w = float(level_power_w(0.0, scenario.vehicle.planner_params))
    pack = scenario.vehicle.battery
    s, p, cell = pack.series_cells, pack.parallel_cells, NEW_CELL
    soc, t, times, volts = 1.0, 0.0, [], []
    while True:
        r = (cell.r0_ohm * float(series_resistance_factor(soc, cell)) + cell.r1_ohm) / p
        ocv = float(ocv_v(soc))
        disc = (s * ocv) ** 2 - 4 * s * r * power_w
        if disc < 0:
            break
        amps = (s * ocv - disc ** 0.5) / (2 * s * r)
        v = ocv - amps * r
        if v < pack.cell_cutoff_v:
            break
        times.append(t)
        volts.append(v)
        soc -= amps / p / pack.cell_capacity_ah / 3600.0
        t += 1.0
    drain_s = times[-1]
    x = 1.0 - np.array(times) / drain_s
    keep = np.array(times) < 0.8 * drain_s
    slope, empty = np.polyfit(x[keep], np.array(volts)[keep], 1)
    b = PX4_SIH_BATTERY
    assert b["drain_s"] == pytest.approx(drain_s, rel=0.01)
    assert b["v_empty"] == pytest.approx(empty, abs=0.01)
    assert b["v_charged"] == pytest.approx(empty + slope, abs=0.01)
