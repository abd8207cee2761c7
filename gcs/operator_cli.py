"""`gcs start`: the operator arms the vehicle and starts its uploaded mission (explicit, never
implied by an upload or a replan)."""

from __future__ import annotations

import argparse
import json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("start", help="arm the vehicle and start its mission (operator action)")
    p.add_argument("--connect", default="udpin:0.0.0.0:14550", metavar="URL",
                   help="udpin:0.0.0.0:14550 (default), udpout:HOST:PORT, tcp:HOST:PORT or a "
                        "serial DEVICE[,BAUD]")
    p.add_argument("--vehicle", type=int, default=1, metavar="N", help="sysid (default 1)")
    p.add_argument("--wait", type=float, default=10.0, metavar="S",
                   help="how long to wait for the vehicle's heartbeat")
    p.add_argument("--json", action="store_true")
    from gcs.daemon_cli import add_signing_flag

    add_signing_flag(p)
    p.set_defaults(handler=_start)


def _start(args: argparse.Namespace) -> int:
    from gcs.daemon_cli import signing_key
    from gcs.cli import ArgumentError
    from gcs.link.connection import check_url
    from gcs.link.operator import OperatorError, arm_and_start

    try:
        url = check_url(args.connect)
    except ValueError as exc:
        raise ArgumentError(str(exc)) from exc
    try:
        res = arm_and_start(url, system_id=args.vehicle, wait_s=args.wait,
                            signing_key=signing_key(args))
    except OperatorError as exc:
        print(f"error: {exc}")
        return 4
    except OSError as exc:  # the link could not be opened (a missing serial device)
        raise ArgumentError(f"connect {url!r}: {exc}") from exc
    out = {"system_id": res.system_id, "armed_s": res.armed_s, "started_s": res.started_s}
    print(json.dumps(out) if args.json else f"vehicle {res.system_id} armed and started "
          f"({res.started_s:.2f} s)")
    return 0
