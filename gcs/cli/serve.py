"""The arguments of `gcs serve` and `gcs upload` (and the identity and signing flags they share
with `gcs start`). Light: the daemon, the planner and the dialect load in the handlers, from
gcs.cli.serve_commands, once a command has been chosen."""

from __future__ import annotations

import argparse
from pathlib import Path

from gcs.solvers import DEFAULT_SOLVER, SOLVER_HELP, SOLVERS
from missions.cli_common import add_json_option, add_signing_flags
from missions.flavour import Flavour
from missions.logs import add_log_format_flag
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID, parse_id


def register(sub: argparse._SubParsersAction) -> None:
    _add_serve(sub)
    _add_upload(sub)


def _add_serve(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser("serve", help="answer replan requests from vehicles (the GCS daemon)",
                       description="The GCS daemon: answer replan requests from vehicles.")
    _common(s)
    s.add_argument("--solver", choices=SOLVERS, default=None,
                   help=f"planner (default {DEFAULT_SOLVER}; config solver, UAV_GCS_SOLVER): {SOLVER_HELP}")
    s.add_argument("--mods", default=None, help="GA modifications (default ABCD)")
    s.add_argument("--seed", type=int, default=None, metavar="N",
                   help="the planner's random seed (default 0)")
    s.add_argument("--deadline", type=float, default=None, metavar="S", dest="deadline_s",
                   help="planning deadline, wall seconds (default the scenario's, 1.5)")
    s.add_argument("--margin", type=float, default=None, metavar="FRAC", dest="margin_frac",
                   help="safety margin (at least the agent's; default the scenario's)")
    s.add_argument("--workers", type=int, default=None, metavar="K",
                   help="planner processes (default 2)")
    s.add_argument("--plain", action="store_true",
                   help="log lines only, even on a terminal (no live view)")
    s.set_defaults(handler=_serve)


def _add_upload(sub: argparse._SubParsersAction) -> None:
    u = sub.add_parser("upload", help="pre-departure: put the original mission on a vehicle and "
                                      "send the agent its leg budgets",
                       description="Upload a mission, verify it by readback and send the agent "
                                   "its leg budgets.")
    _common(u)
    u.add_argument("--mission", type=Path, default=None, metavar="FILE",
                   help="mission file (.plan, .waypoints, .yaml); default: the scenario's "
                        "original trajectory")
    u.add_argument("--vehicle", type=int, default=1, metavar="N", help="sysid (default 1)")
    u.add_argument("--wait", type=float, default=10.0, metavar="S",
                   help="how long to wait for the vehicle's heartbeat")
    add_json_option(u, "the upload's record")
    u.set_defaults(handler=_upload)


def _serve(args: argparse.Namespace) -> int:
    from gcs.cli.serve_commands import serve

    return serve(args)


def _upload(args: argparse.Namespace) -> int:
    from gcs.cli.serve_commands import upload

    return upload(args)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, default=None, metavar="FILE",
                   help="YAML settings (UAV_GCS_* env vars and these flags override it; every "
                        "setting: gcs/data/gcs.example.yaml)")
    p.add_argument("--connect", action="append", default=None, metavar="URL",
                   help="udpin:0.0.0.0:14550 (default), udpout:HOST:PORT, tcp:HOST:PORT or a "
                        "serial DEVICE[,BAUD] (/dev/ttyUSB0,57600); repeat for several links")
    p.add_argument("--scenario", default=None, help="environment and vehicle to plan for "
                                                    "(shipped name or YAML file)")
    p.add_argument("--flavour", choices=[f.value for f in Flavour], default=None,
                   help="mission numbering; default: from the vehicle's heartbeat")
    p.add_argument("--state-dir", default=None, metavar="DIR",
                   help="where the uploaded missions are recorded (default "
                        "$XDG_STATE_HOME/uav-replan/gcs, ~/.local/state/uav-replan/gcs)")
    add_identity_flags(p)
    p.add_argument("--peer", action="append", default=None, metavar="HOST:PORT", dest="peers",
                   help="an address a listening link always answers (repeat; config peers)")
    p.add_argument("--trust", action="append", default=None, metavar="SYSID:COMPID",
                   dest="trusted", help="an identity an unsigned listening link also answers "
                                        "(0: any; repeat; config trusted)")
    add_signing_flags(p)
    add_log_format_flag(p)


def add_identity_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--system-id", type=parse_id, default=None, metavar="N",
                   help=f"the MAVLink system id this GCS sends as, 1..255 (default "
                        f"{GCS_SYSTEM_ID}; config system_id, UAV_GCS_SYSTEM_ID)")
    p.add_argument("--component-id", type=parse_id, default=None, metavar="N",
                   help=f"the MAVLink component id this GCS sends as, 1..255 (default "
                        f"{GCS_COMPONENT_ID}, MAV_COMP_ID_PATHPLANNER: not QGroundControl's 190; "
                        f"config component_id, UAV_GCS_COMPONENT_ID); the agents must trust it")
