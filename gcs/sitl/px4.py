"""The user's PX4 SITL with its built-in simulator SIH, headless, started for one flight at the
scenario's base.

PX4's GCS MAVLink instance sends to UDP 14550, its onboard one to 14540 (the agent's), and its
payload one to 14030: the spare port ``gcs start`` and the flight's watcher use while ``gcs
serve`` holds 14550. SIH takes the start position from ``PX4_HOME_LAT/LON`` (1e-7 degrees) and
its altitude from the parameter ``SIH_LOC_H0``, which it reads only as it starts: PX4 boots once
to take the scenario's vehicle into its parameter file, and flies on its second boot.

PX4's battery simulator measures no current and drains the pack in proportion to the time armed:
the voltage runs linearly from ``BAT1_V_CHARGED`` to ``BAT1_V_EMPTY`` per cell over
``SIM_BAT_DRAIN`` seconds. The parameters below make that line the one the agent's cell model
gives the scenario's pack at the flat SITL model's hover power (``PX4_SIH_BATTERY``), so the
pack PX4 flies and the one the agent models drain alike. The agent, told no current, takes it
from the performance model (``battery.current_fallback``), and is told the line's error as the
voltage noise (``agent_settings``).
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

from gcs.sitl.autopilot import (
    ParamSet,
    Sitl,
    SitlError,
    base_lla,
    stop_group,
    wait_for_text,
)
from gcs.procs import popen_kwargs
from gcs.sitl.link import set_params
from missions.mavlink.modes import Px4AutoSub, Px4Main, px4_custom_mode
from missions.performance import level_power_w
from missions.scenario import Scenario

GCS_URL = "udpin:127.0.0.1:14550"
COMPANION_URL = "udpin:127.0.0.1:14540"
SPARE_URL = "udpin:127.0.0.1:14030"
LOCK_FILE = Path("/tmp/px4-sock-0")  # PX4 instance 0's client socket, left by a killed one
PARAM_SAVE_S = 3.0  # PX4 writes changed parameters to its file within a second or so

PX4_AUTO_MISSION = px4_custom_mode(Px4Main.AUTO, Px4AutoSub.MISSION)
PX4_AUTO_LOITER = px4_custom_mode(Px4Main.AUTO, Px4AutoSub.LOITER)

# The line PX4's simulated pack follows, fitted (least squares over the first 80 % of the
# discharge) to the agent's cell model discharging the default scenario's 4S4P pack of 2.2 Ah
# cells at 188 W, the flat model's hover draw: 3.76 V per cell loaded when full, 3.11 V at the
# end of the line, 2250 s from full to empty (tests/gcs/sitl/test_px4.py re-derives them).
PX4_SIH_BATTERY = {"v_charged": 3.76, "v_empty": 3.11, "drain_s": 2250.0}
CELL_RESISTANCE_OHM = 0.0697 + 0.0534  # the agent's cell model: r0 + r1, a new cell's
# The line departs from the cell model's curve by up to 47 mV: the agent is told a cell-voltage
# noise of 50 mV (10 mV by default), so its filter leans on the charge drawn, which PX4's
# simulator drains as the flat model's power does, rather than on the voltage.
VOLTAGE_NOISE_V = 0.05
# The agent waits this long for a plan (vehicle seconds) at 1x. PX4 runs SIH sped up while the
# GCS plans and uploads in wall time, so the agent is given the same wall time at any speed-up.
PLAN_TIMEOUT_S = 30.0


def agent_settings(speedup: float) -> str:
    """``onboard run --config`` for PX4 SIH: the voltage noise above, and the plan wait."""
    return (f"battery:\n  voltage_noise_v: {VOLTAGE_NOISE_V}\n"
            f"policy:\n  plan_timeout_s: {PLAN_TIMEOUT_S * max(speedup, 1.0):g}\n")


def vehicle_params(scenario: Scenario) -> tuple[ParamSet, ...]:
    """The scenario's vehicle on PX4: its pack, its cruise speed, its start altitude."""
    pack = scenario.vehicle.battery
    params = scenario.vehicle.planner_params
    _, _, alt = base_lla(scenario)
    b = PX4_SIH_BATTERY
    return (
        ParamSet(name="SIH_LOC_H0", value=round(alt, 2)),
        ParamSet(name="BAT1_N_CELLS", value=pack.series_cells, integer=True),
        ParamSet(name="BAT1_CAPACITY", value=round(pack.cell_capacity_ah * pack.parallel_cells
                                                   * 1000.0)),
        ParamSet(name="BAT1_V_CHARGED", value=b["v_charged"]),
        ParamSet(name="BAT1_V_EMPTY", value=b["v_empty"]),
        ParamSet(name="SIM_BAT_DRAIN", value=b["drain_s"]),
        ParamSet(name="SIM_BAT_MIN_PCT", value=0.0),  # PX4's default stops the drain at 50 %
        ParamSet(name="MPC_XY_CRUISE", value=params.cruise_speed_m_s),
        # The model's acceleration, and ramps as short as its (it has no jerk limit): PX4's
        # default 4 m/s3 ramps so gently that the first seconds of each leg look like steady
        # flight below the cruise speed.
        ParamSet(name="MPC_ACC_HOR", value=2.5),
        ParamSet(name="MPC_JERK_AUTO", value=20.0),
        # SIH's default drag (1 N per m/s on its 1 kg frame) holds the vehicle a metre per
        # second or more below the cruise speed for ten seconds of each leg, while the velocity
        # loop's integrator catches up; what flying costs is in the performance model anyway.
        ParamSet(name="SIH_KDV", value=0.1),
    )


def fault_params(scenario: Scenario) -> tuple[ParamSet, ...]:
    """A series cell loss as PX4's battery simulator can have one: a cell fewer in the pack
    (its voltage is the cell count times the cell voltage). The remaining cells carry the whole
    draw, so the pack drains faster by the same ratio, and at the higher current each cell sags
    further: the line is lowered by that extra drop (the agent's cell resistance times the
    current's rise at the line's middle voltage and the hover draw)."""
    fault = scenario.fault
    if fault is None:
        return ()
    if fault.type.value != "cell_loss" or fault.arrangement != "series":
        raise SitlError(f"PX4 SITL: only a series cell loss is injected, not {fault.type.value} "
                        f"({fault.arrangement})")
    cells = scenario.vehicle.battery.series_cells
    left = cells - round(fault.magnitude)
    if left < 1:
        raise SitlError(f"PX4 SITL: a {cells}S pack cannot lose {fault.magnitude:g} cells")
    b = PX4_SIH_BATTERY
    sag_v = fault_sag_v(scenario, cells_left=left)
    return (ParamSet(name="BAT1_N_CELLS", value=left, integer=True),
            ParamSet(name="SIM_BAT_DRAIN", value=b["drain_s"] * left / cells),
            ParamSet(name="BAT1_V_CHARGED", value=round(b["v_charged"] - sag_v, 3)),
            ParamSet(name="BAT1_V_EMPTY", value=round(b["v_empty"] - sag_v, 3)))


def fault_sag_v(scenario: Scenario, *, cells_left: int) -> float:
    """How much further each cell sags once ``cells_left`` series cells carry the hover draw."""
    pack = scenario.vehicle.battery
    b = PX4_SIH_BATTERY
    middle_v = (b["v_charged"] + b["v_empty"]) / 2.0
    power_w = float(level_power_w(0.0, scenario.vehicle.planner_params))
    rise_a = power_w / middle_v * (1.0 / cells_left - 1.0 / pack.series_cells)
    return rise_a * CELL_RESISTANCE_OHM / pack.parallel_cells


@contextlib.contextmanager
def px4(binary: Path, workdir: Path, scenario: Scenario, *, speedup: float,
        ready_timeout_s: float = 120.0) -> Iterator[Sitl]:
    """PX4 SITL (SIH) in its own process group with the scenario's vehicle; stopped on exit."""
    etc = binary.parents[1] / "etc"
    if not etc.is_dir():
        raise SitlError(f"{binary}: no etc folder at {etc} (a PX4 build folder has bin and etc)")
    for port in (14550, 14540, 14030):
        if _udp_port_taken(port):
            raise SitlError(f"UDP port {port} is in use: another PX4 SITL or client holds it")
    workdir.mkdir(parents=True, exist_ok=True)
    lat, lon, _ = base_lla(scenario)
    env = {**os.environ, "PX4_SYS_AUTOSTART": "10040", "PX4_SIMULATOR": "sihsim",
           "PX4_SIM_MODEL": "sihsim_quadx", "PX4_HOME_LAT": str(round(lat * 1e7)),
           "PX4_HOME_LON": str(round(lon * 1e7)), "PX4_SIM_SPEED_FACTOR": f"{speedup:g}"}
    # First boot: the scenario's vehicle into the working folder's parameter file. SIH reads
    # its start altitude only as it starts, so the flight is the second boot.
    with _running(binary, etc, workdir, env, workdir / "px4-setup.log", ready_timeout_s):
        set_params(SPARE_URL, vehicle_params(scenario))
        time.sleep(PARAM_SAVE_S)
    with _running(binary, etc, workdir, env, workdir / "px4.log", ready_timeout_s) as log:
        yield Sitl(autopilot="px4", gcs_url=GCS_URL, companion_url=COMPANION_URL,
                   spare_url=SPARE_URL, workdir=workdir, log=log,
                   mission_modes=frozenset({PX4_AUTO_MISSION}),
                   hold_modes=frozenset({PX4_AUTO_LOITER}), fault=fault_params(scenario),
                   agent_settings=agent_settings(speedup))


@contextlib.contextmanager
def _running(binary: Path, etc: Path, workdir: Path, env: dict[str, str], log: Path,
             ready_timeout_s: float) -> Iterator[Path]:
    """PX4 in its own process group until the block ends, dying with this process
    (``gcs.procs.popen_kwargs``) if it is killed; its log's path."""
    with contextlib.suppress(FileNotFoundError):
        LOCK_FILE.unlink()
    with log.open("wb") as out:
        proc = subprocess.Popen([str(binary), "-d", "-w", str(workdir), str(etc)], cwd=workdir,
                                env=env, stdout=out, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, **popen_kwargs())
    try:
        wait_for_text(log, "Startup script returned", proc, timeout_s=ready_timeout_s)
        yield log
    finally:
        stop_group(proc)
        with contextlib.suppress(FileNotFoundError):
            LOCK_FILE.unlink()


def _udp_port_taken(port: int) -> bool:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return True
    return False
