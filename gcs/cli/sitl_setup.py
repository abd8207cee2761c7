"""`gcs sitl-setup`: the files to fly a scenario beside a SITL autopilot by hand (docs/sitl.md),
the ones `gcs demo --sitl` writes for its own flights."""

from __future__ import annotations

import argparse
from pathlib import Path

from missions.cli_common import add_json_option, fail, json_on_stdout, write_json
from missions.exit_codes import ExitCode

ROLES = {
    "scenario": "the scenario with the SITL vehicle's flat performance model: for gcs serve "
                "and onboard run",
    "frame": "ArduCopter's frame: --model +:frame.json",
    "vehicle": "the vehicle's parameters (ArduCopter: --defaults copter.parm,vehicle.parm; "
               "PX4: px4-param set NAME VALUE each)",
    "agent": "onboard run --config: the pack's voltage noise and the plan wait",
    "fault": "the scenario's fault, set at its onset",
}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sitl-setup", help="write the files to fly a scenario beside a SITL by hand",
                       description="Write what a SITL autopilot and the tools need to fly a "
                                   "scenario as gcs demo --sitl flies it: the scenario with the "
                                   "SITL vehicle's model, the autopilot's vehicle and the fault "
                                   "as its parameters.")
    p.add_argument("autopilot", choices=("ardupilot", "px4"), help="the SITL autopilot")
    p.add_argument("--scenario", default="default", help="shipped scenario name or YAML file")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="the folder to write to (made if missing; its files are replaced)")
    p.add_argument("--speedup", type=float, default=1.0, metavar="X",
                   help="the SITL's speed-up (PX4: the agent's plan wait scales with it)")
    add_json_option(p, "what was written")
    p.set_defaults(handler=_setup)


def _setup(args: argparse.Namespace) -> int:
    from gcs.sitl.autopilot import SitlError
    from gcs.sitl.setup import write_setup
    from missions.loader import load_scenario

    if not args.speedup > 0:
        return fail("gcs sitl-setup", f"--speedup must be positive, got {args.speedup}")
    scenario = load_scenario(args.scenario)
    try:
        setup = write_setup(scenario, autopilot=args.autopilot, folder=args.out,
                            speedup=args.speedup)
    except SitlError as exc:
        return fail("gcs sitl-setup", f"{scenario.source}: fault: {exc}")
    except OSError as exc:
        return fail("gcs sitl-setup", f"{args.out}: {exc.strerror or exc}")
    if args.json is not None:
        write_json(setup.to_json(), args.json)
    if not json_on_stdout(args):
        print(f"{args.autopilot} SITL, scenario {scenario.name}: wrote {setup.folder}")
        for role, path in setup.files.items():
            print(f"  {path.name:<14} {ROLES[role]}")
        lat, lon, alt = setup.home_lla
        print(f"home (the scenario's base): {lat:.7f},{lon:.7f},{alt:.2f}")
        if setup.fault:
            params = ", ".join(f"{p.name} {p.value:g}" for p in setup.fault)
            print(f"fault at {setup.fault_onset_s:g} s after take-off: {params}")
    return ExitCode.OK
