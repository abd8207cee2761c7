"""The user's SITL build, started for one flight at the scenario's base: what every autopilot
shares (``Sitl``, finding the binary, the scenario with the SITL vehicle's performance model,
stopping it), and ArduCopter's launcher (PX4's is ``gcs.sitl.px4``).

ArduCopter's default SITL frame has an unlimited battery, so the vehicle is described to it in a
frame file (``--model +:frame.json``): the scenario vehicle's mass, a reference draw, and the
scenario's pack (series cells at 4.2 V full, capacity, resistance). A
parameter file sets the cruise speed and acceleration the scenario's performance model assumes.
TCP 5760 (SERIAL0) is the GCS port, 5762 (SERIAL1) the companion's, 5763 (SERIAL2) a spare one
the flight uses to start the vehicle, watch it and inject the fault.

The scenario's fault is injected through ArduPilot SITL's own parameters (``fault_params``): a
series cell loss as the energy it costs (``SIM_BATT_VOLTAGE``). Other faults are refused before
the SITL starts.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import yaml

from gcs.procs import popen_kwargs
from missions.mavlink.modes import CopterMode
from missions.performance import wind_speed_from_force
from missions.scenario import FaultType, Scenario

ARDUPILOT_ENV = "ARDUPILOT_SITL"
PX4_ENV = "PX4_SITL"
BINARY_ENV = {"ardupilot": ARDUPILOT_ENV, "px4": PX4_ENV}
BINARY_HINT = {"ardupilot": "build/sitl/bin/arducopter of your ardupilot build",
               "px4": "build/px4_sitl_default/bin/px4 of your PX4-Autopilot build"}
GCS_URL = "tcp:127.0.0.1:5760"
COMPANION_URL = "tcp:127.0.0.1:5762"
SPARE_URL = "tcp:127.0.0.1:5763"
FULL_CELL_V = 4.2
NOMINAL_CELL_V = 3.8
CELL_R0_OHM = 0.07  # the agent's cell model's series resistance, rounded
COPTER_AUTO, COPTER_BRAKE = int(CopterMode.AUTO), int(CopterMode.BRAKE)  # mission; agent's hold
FRAME_FILE = "frame.json"  # --model +:frame.json
VEHICLE_FILE = "vehicle.parm"  # --defaults copter.parm,vehicle.parm
FAULT_CELL_V = 3.70  # the resting voltage per cell the injected fault leaves the pack at


# ArduCopter SITL's multicopter, flying this frame, measured from its own dataflash log (BAT
# against EKF velocity): 188 W hovering, 191 W at 6 m/s, 205-210 W climbing at 2.5 m/s. Its
# motor model has no translational lift, so forward flight costs about what hovering does; the
# shipped model's shape (223 W hovering, 188 W at 6 m/s) would make every cruise leg after a
# dwell look like an extra load to the agent. The fit keeps the shipped mass, profile power,
# tip speed and avionics; a large induced velocity flattens the induced term. Climbing, the SITL
# spends less than any physical efficiency allows (m g v / 3.2): the model keeps 1.0, the
# largest the scenario schema takes, and so over-states climbs (the safe side).
FRAME_REFERENCE_DRAW_W = 185.4  # refVoltage x refCurrent of the frame the model was fitted on
ARDUCOPTER_SITL_MODEL = {
    "induced_power_w": 89.0,
    "hover_induced_velocity_m_s": 30.0,
    "parasite_coefficient_w_s3_m3": 0.015,
    "climb_efficiency": 1.0,
}


def sitl_scenario(scenario: Scenario, path: Path, *, vehicle_name: str = "arducopter",
                  calm: bool = False) -> Path:
    """The scenario with the flat performance model of the SITL vehicles (ArduCopter's measured
    one; PX4's simulated battery drains in proportion to time, which a flat model describes),
    written to ``path`` for the tools: planner and agent then model the vehicle that actually
    flies. ``calm``: without wind, for a simulator that has none (PX4's SIH)."""
    source = Path(scenario.source)
    doc = yaml.safe_load(source.read_text(encoding="utf-8"))
    doc["environment"] = str((source.parent / doc["environment"]).resolve())
    doc["name"] = f"{scenario.name}-{vehicle_name}-sitl"
    vehicle = doc.setdefault("vehicle", {})
    for key in ("planner", "truth"):
        vehicle[key] = {**vehicle.get(key, {}), **ARDUCOPTER_SITL_MODEL}
    if calm:
        doc["wind"] = {**doc.get("wind", {}), "force_n": 0.0}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


class SitlError(Exception):
    """The SITL could not be found or started; the message says what to do."""


@dataclass(frozen=True, slots=True, kw_only=True)
class ParamSet:
    """One autopilot parameter to set over MAVLink (PARAM_SET), as a float or an int32."""

    name: str
    value: float
    integer: bool = False


@dataclass(frozen=True, slots=True, kw_only=True)
class Sitl:
    """A running SITL: where each tool connects, its flight modes and the scenario's fault."""

    autopilot: str  # ardupilot | px4
    gcs_url: str
    companion_url: str
    spare_url: str  # for ``gcs start`` and the flight's watcher, while ``gcs serve`` holds gcs_url
    workdir: Path
    log: Path
    mission_modes: frozenset[int]  # HEARTBEAT.custom_mode values of flying the mission
    hold_modes: frozenset[int]  # ... and of the agent's hold
    fault: tuple[ParamSet, ...]  # set when the scenario's fault comes (its onset after take-off)
    agent_settings: str = ""  # YAML for ``onboard run --config`` (empty: none)


def find_binary(flag: Path | None, *, autopilot: str = "ardupilot",
                env: dict[str, str] | None = None) -> Path:
    """``--sitl-binary`` or the autopilot's variable (``$ARDUPILOT_SITL``, ``$PX4_SITL``): an
    executable file, or SitlError naming both."""
    variable = BINARY_ENV[autopilot]
    value = str(flag) if flag is not None else (env if env is not None else os.environ).get(
        variable, "")
    if not value:
        raise SitlError(f"no {autopilot} SITL binary: give --sitl-binary PATH or set "
                        f"{variable} ({BINARY_HINT[autopilot]})")
    path = Path(value)
    if not path.is_file() or not os.access(path, os.X_OK):
        raise SitlError(f"{value}: not an executable file (--sitl-binary / {variable})")
    return path


def base_lla(scenario: Scenario) -> tuple[float, float, float]:
    """Where the vehicle starts: the scenario's base, in degrees and metres AMSL."""
    env = scenario.environment
    lat, lon, alt = env.to_geodetic((env.base.east_m, env.base.north_m, env.base.alt_m))
    return float(lat), float(lon), float(alt)


def default_params_file(binary: Path) -> Path:
    """The checkout's copter defaults, three folders above ``build/sitl/bin/arducopter``."""
    return binary.parents[3] / "Tools" / "autotest" / "default_params" / "copter.parm"


def frame_model(scenario: Scenario) -> dict[str, float]:
    """ArduPilot's multicopter frame parameters for the scenario's vehicle mass and pack, with
    the reference draw ``ARDUCOPTER_SITL_MODEL`` was measured on."""
    params = scenario.vehicle.planner_params
    pack = scenario.vehicle.battery
    nominal_v = NOMINAL_CELL_V * pack.series_cells
    return {
        "mass": params.mass_kg,
        "refVoltage": nominal_v,
        "refCurrent": FRAME_REFERENCE_DRAW_W / nominal_v,
        "maxVoltage": FULL_CELL_V * pack.series_cells,
        "battCapacityAh": pack.cell_capacity_ah * pack.parallel_cells,
        "refBatRes": CELL_R0_OHM * pack.series_cells / pack.parallel_cells,
    }


def vehicle_params(scenario: Scenario) -> str:
    """A parameter file: waypoint speed and acceleration as the performance model has them."""
    params = scenario.vehicle.planner_params
    pack = scenario.vehicle.battery
    lines = {
        "WPNAV_SPEED": round(params.cruise_speed_m_s * 100),  # cm/s
        "WPNAV_ACCEL": 250,  # cm/s/s: the simulator's 2.5 m/s2
        "WPNAV_JERK": 20,  # m/s3: ramps as short as the model's (it has no jerk limit)
        "BATT_CAPACITY": round(pack.cell_capacity_ah * pack.parallel_cells * 1000),  # mAh
        # The scenario's wind; ArduPilot's SIM_WIND_DIR is where it blows from, as ours.
        "SIM_WIND_SPD": round(wind_speed_from_force(scenario.wind.force_n, params), 2),
        "SIM_WIND_DIR": round(scenario.wind.from_deg),
    }
    return "".join(f"{name} {value}\n" for name, value in lines.items())


def param_text(param: ParamSet) -> str:
    return str(round(param.value)) if param.integer else f"{param.value:g}"


def param_file(params: tuple[ParamSet, ...]) -> str:
    """``NAME VALUE`` lines: ArduPilot's ``--defaults`` format, and the pairs ``px4-param set``
    takes."""
    return "".join(f"{p.name} {param_text(p)}\n" for p in params)


def write_vehicle_files(scenario: Scenario, folder: Path) -> dict[str, Path]:
    """ArduCopter's frame file and parameter file for the scenario's vehicle, in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    frame, params = folder / FRAME_FILE, folder / VEHICLE_FILE
    frame.write_text(json.dumps(frame_model(scenario), indent=1) + "\n", encoding="utf-8")
    params.write_text(vehicle_params(scenario), encoding="utf-8")
    return {"frame": frame, "vehicle": params}


def fault_params(scenario: Scenario) -> tuple[ParamSet, ...]:
    """The scenario's fault as ArduPilot SITL parameters, set in this order at its onset."""
    fault = scenario.fault
    if fault is None:
        return ()
    if fault.type is FaultType.CELL_LOSS and fault.arrangement == "series":
        # ArduPilot keeps the pack's cell count, so a cell loss is injected as the energy it
        # costs: SIM_BATT_VOLTAGE set to a resting voltage re-bases the simulated pack's state
        # of charge on it (ArduPilot's SITL battery re-reads it when the parameter changes).
        return (ParamSet(name="SIM_BATT_VOLTAGE",
                         value=FAULT_CELL_V * scenario.vehicle.battery.series_cells),)
    raise SitlError(f"ArduPilot SITL: only a series cell loss is injected (SIM_BATT_VOLTAGE), "
                    f"not {fault.type.value} ({fault.arrangement})")


@contextlib.contextmanager
def ardupilot(binary: Path, workdir: Path, scenario: Scenario, *, speedup: float,
              defaults: Path | None = None, ready_timeout_s: float = 120.0) -> Iterator[Sitl]:
    """ArduCopter SITL in its own process group, ready to take a mission; stopped on exit, and
    dying with this process (``gcs.procs.popen_kwargs``) if it is killed."""
    defaults = defaults or default_params_file(binary)
    fault = fault_params(scenario)
    if not defaults.is_file():
        raise SitlError(f"{defaults}: no ArduCopter parameter defaults there")
    write_vehicle_files(scenario, workdir)
    lat, lon, alt = base_lla(scenario)
    log = workdir / "arducopter.log"
    if port_taken(5760):
        raise SitlError("TCP port 5760 is in use: another SITL or client holds it")
    with log.open("wb") as out:
        # The frame file is named relative to the working folder: ArduPilot's model string
        # takes it after a colon and does not accept an absolute path there.
        proc = subprocess.Popen(
            [str(binary), "--model", f"+:{FRAME_FILE}", "--speedup", f"{speedup:g}",
             "--defaults", f"{defaults},{VEHICLE_FILE}",
             "--home", f"{lat:.7f},{lon:.7f},{alt:.2f},0", "-I0"],
            cwd=workdir, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            **popen_kwargs())
    try:
        wait_for_text(log, "Waiting for connection", proc, timeout_s=ready_timeout_s)
        yield Sitl(autopilot="ardupilot", gcs_url=GCS_URL, companion_url=COMPANION_URL,
                   spare_url=SPARE_URL, workdir=workdir, log=log,
                   mission_modes=frozenset({COPTER_AUTO}), hold_modes=frozenset({COPTER_BRAKE}),
                   fault=fault)
    finally:
        stop_group(proc)


def stop_group(proc: subprocess.Popen[bytes], *, grace_s: float = 10.0) -> None:
    """SIGTERM to the process group, SIGKILL after ``grace_s``."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)


def port_taken(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


def wait_for_text(log: Path, text: str, proc: subprocess.Popen[bytes], *,
                  timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise SitlError(f"the SITL exited ({proc.returncode}): "
                            f"{log.read_text(errors='replace')[-600:]}")
        if text in log.read_text(errors="replace"):
            return
        time.sleep(0.2)
    raise SitlError(f"the SITL printed no {text!r} within {timeout_s:g} s (log {log})")
