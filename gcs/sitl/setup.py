"""The files a SITL autopilot and the tools need to fly a scenario by hand, as `gcs demo --sitl`
flies it: the scenario with the SITL vehicle's flat performance model (for `gcs serve` and
`onboard run`), the autopilot's vehicle (ArduCopter's frame file and parameter file; PX4's
parameters), the scenario's fault as that autopilot's parameters, and the agent's settings.

`gcs sitl-setup AUTOPILOT --out DIR` writes them; the demo's launchers write the same ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from gcs.sitl import autopilot as ardupilot_vehicle
from gcs.sitl import px4 as px4_vehicle
from gcs.sitl.autopilot import (
    VEHICLE_FILE,
    ParamSet,
    base_lla,
    param_file,
    param_text,
    sitl_scenario,
    write_vehicle_files,
)
from missions.loader import load_scenario
from missions.scenario import Scenario

SCENARIO_FILE = "scenario.yaml"
FAULT_FILE = "fault.parm"
AGENT_FILE = "agent.yaml"
VEHICLE_NAMES = {"ardupilot": "arducopter", "px4": "px4-sih"}


@dataclass(frozen=True, slots=True, kw_only=True)
class SitlSetup:
    """What was written for one autopilot, and what the fault sets at its onset."""

    autopilot: str
    folder: Path
    files: dict[str, Path]  # role -> path: scenario, frame, vehicle, fault, agent
    home_lla: tuple[float, float, float]  # degrees, degrees, m AMSL
    fault: tuple[ParamSet, ...]
    fault_onset_s: float | None  # after take-off

    def to_json(self) -> dict[str, object]:
        lat, lon, alt = self.home_lla
        return {"autopilot": self.autopilot, "folder": str(self.folder),
                "files": {role: str(path) for role, path in self.files.items()},
                "home": {"lat_deg": lat, "lon_deg": lon, "alt_m": alt},
                "fault": {p.name: param_text(p) for p in self.fault},
                "fault_onset_s": self.fault_onset_s}


def write_setup(scenario: Scenario, *, autopilot: str, folder: Path,
                speedup: float = 1.0) -> SitlSetup:
    """Every file, for ``autopilot`` (ardupilot | px4), derived as the demo derives them from
    the scenario with the SITL vehicle's model; SitlError for a fault the autopilot's SITL
    cannot inject, before anything is written."""
    fault_of = ardupilot_vehicle.fault_params if autopilot == "ardupilot" else \
        px4_vehicle.fault_params
    fault_of(scenario)  # refuses what it cannot inject
    folder.mkdir(parents=True, exist_ok=True)
    path = sitl_scenario(scenario, folder / SCENARIO_FILE, vehicle_name=VEHICLE_NAMES[autopilot],
                         calm=autopilot == "px4")  # SIH simulates no wind
    flown = load_scenario(str(path))
    files = {"scenario": path}
    if autopilot == "ardupilot":
        files.update(write_vehicle_files(flown, folder))
    else:
        files["vehicle"] = folder / VEHICLE_FILE
        files["vehicle"].write_text(param_file(px4_vehicle.vehicle_params(flown)),
                                    encoding="utf-8")
        files["agent"] = folder / AGENT_FILE
        files["agent"].write_text(px4_vehicle.agent_settings(speedup), encoding="utf-8")
    fault = fault_of(flown)
    files["fault"] = folder / FAULT_FILE
    files["fault"].write_text(param_file(fault), encoding="utf-8")
    onset = flown.fault.onset_s if flown.fault is not None else None
    return SitlSetup(autopilot=autopilot, folder=folder, files=files,
                     home_lla=base_lla(flown), fault=fault, fault_onset_s=onset)
