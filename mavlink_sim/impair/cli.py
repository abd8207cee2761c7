"""``python -m mavlink_sim.impair --listen 127.0.0.1:P --forward 127.0.0.1:Q --loss 0.3 ...``

Each impairment option takes one value for both directions or ``TO_TARGET,TO_CLIENT``
(``--loss 0.3,0.1``). Runs until Ctrl-C or ``--duration-s``; prints the counters as one JSON
object on stdout at the end. Exit 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import sys
from collections.abc import Sequence

from mavlink_sim.impair.proxy import Address, Impairment, ImpairmentProxy
from missions.cli_common import CliParser

_OPTIONS = {  # flag -> Impairment field
    "loss": "drop_p", "duplicate": "duplicate_p", "reorder": "reorder_p",
    "corrupt": "corrupt_p", "delay-ms": "delay_ms", "jitter-ms": "jitter_ms",
    "rate-bps": "rate_bps",
}
_HELP = {  # flag -> what its value means
    "loss": "probability a datagram is dropped", "duplicate": "probability it is sent twice",
    "reorder": "probability it is held until after the next one", "corrupt": "probability one byte "
    "of it is XOR-ed", "delay-ms": "added latency, ms", "jitter-ms": "uniform 0..J extra latency, ms",
    "rate-bps": "link rate in bit/s, datagrams queue to it (0: unlimited)",
}


def _address(text: str) -> Address:
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit():
        raise argparse.ArgumentTypeError(f"{text!r}: expected HOST:PORT")
    return host, int(port)


def _pair(text: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected X or X,Y") from None
    if len(values) not in (1, 2):
        raise argparse.ArgumentTypeError(f"{text!r}: expected X or X,Y")
    return (values[0], values[-1])


def parser() -> argparse.ArgumentParser:
    p = CliParser(prog="python -m mavlink_sim.impair", description=__doc__,
                  formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--listen", type=_address, required=True, metavar="HOST:PORT",
                   help="where clients write")
    p.add_argument("--forward", type=_address, required=True, metavar="HOST:PORT",
                   help="the target endpoint")
    for flag in _OPTIONS:
        p.add_argument(f"--{flag}", type=_pair, default=(0.0, 0.0), metavar="X[,Y]",
                       help=f"{_HELP[flag]} (X both ways, or TO_TARGET,TO_CLIENT; default 0)")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="seed of the impairments' random draws")
    p.add_argument("--duration-s", type=float, default=0.0, metavar="S",
                   help="how long to run, seconds (default 0: until Ctrl-C)")
    return p


def impairments(args: argparse.Namespace) -> tuple[Impairment, Impairment]:
    up = {field: getattr(args, flag.replace("-", "_"))[0] for flag, field in _OPTIONS.items()}
    down = {field: getattr(args, flag.replace("-", "_"))[1] for flag, field in _OPTIONS.items()}
    return Impairment(**up), Impairment(**down)


async def serve(args: argparse.Namespace) -> None:
    to_target, to_client = impairments(args)
    proxy = ImpairmentProxy(target=args.forward, listen=args.listen, to_target=to_target,
                            to_client=to_client, seed=args.seed)
    async with proxy:
        print(f"impairment proxy on {proxy.address[0]}:{proxy.port} -> "
              f"{args.forward[0]}:{args.forward[1]}", file=sys.stderr, flush=True)
        with contextlib.suppress(asyncio.CancelledError):
            if args.duration_s > 0:
                await asyncio.sleep(args.duration_s)
            else:
                await asyncio.Event().wait()
        c = proxy.counters()
        # Printed here, not by main: on Ctrl-C asyncio.run raises after this coroutine ends.
        print(json.dumps({"to_target": c.to_target.as_dict(), "to_client": c.to_client.as_dict(),
                          "clients": c.clients, "refused_clients": c.refused_clients}),
              flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    try:
        impairments(args)
        ImpairmentProxy(target=args.forward, listen=args.listen)
    except ValueError as exc:
        p.error(str(exc))
    with contextlib.suppress(KeyboardInterrupt):
        asyncio.run(serve(args))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
