"""`gcs start`: the operator arms the vehicle and starts its uploaded mission (explicit, never
implied by an upload or a replan)."""

from __future__ import annotations

import argparse
from pathlib import Path

from gcs.cli.serve import add_identity_flags
from missions.cli_common import add_json_option, add_signing_flags, fail, json_on_stdout, write_json
from missions.exit_codes import ExitCode
from missions.logs import add_log_format_flag


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("start", help="arm the vehicle and start its mission (operator action)",
                       description="Arm the vehicle and start its uploaded mission.")
    p.add_argument("--config", type=Path, default=None, metavar="FILE",
                   help="YAML settings, as for serve (UAV_GCS_* env vars and these flags override "
                        "it)")
    p.add_argument("--connect", default=None, metavar="URL",
                   help="the link (default: the config's first, udpin:0.0.0.0:14550); also "
                        "udpout:HOST:PORT, tcp:HOST:PORT or a serial DEVICE[,BAUD]")
    p.add_argument("--vehicle", type=int, default=1, metavar="N", help="sysid (default 1)")
    p.add_argument("--wait", type=float, default=10.0, metavar="S",
                   help="how long to wait for the vehicle's heartbeat")
    add_json_option(p, "the start's record")
    add_identity_flags(p)
    add_signing_flags(p)
    add_log_format_flag(p)
    p.set_defaults(handler=_start)


def _start(args: argparse.Namespace) -> int:
    from gcs.cli.serve_commands import config_from, setup_logging, signing_key
    from gcs.cli import ArgumentError
    from gcs.link.operator import OperatorError, arm_and_start
    from missions.mavlink.ports import PortInUseError

    config = config_from(args)  # --connect checked there: exit 2 naming it
    setup_logging(log_format=config.log_format)  # stderr, like serve and upload
    url = config.connect[0]
    try:
        res = arm_and_start(url, system_id=args.vehicle, wait_s=args.wait,
                            source_system=config.system_id,
                            source_component=config.component_id,
                            signing_key=signing_key(args))
    except OperatorError as exc:
        return fail("gcs start", str(exc), ExitCode.LINK)
    except PortInUseError:
        raise  # gcs.cli.main: exit 2 naming the port
    except OSError as exc:  # the link could not be opened (a missing serial device)
        raise ArgumentError(f"connect {url!r}: {exc}") from exc
    out = {"system_id": res.system_id, "armed_s": res.armed_s, "started_s": res.started_s}
    if args.json is not None:
        write_json(out, args.json)
    if not json_on_stdout(args):
        print(f"vehicle {res.system_id} armed and started ({res.started_s:.2f} s)")
    return ExitCode.OK
