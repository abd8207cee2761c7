"""``onboard run``: the agent's composition root (arguments -> AgentConfig -> link -> agent);
``onboard bench``: the estimator and fault-detection benchmark, whose flight driver is
``bench.onboard.flights`` (it flies the simulator, which ``onboard`` may not import), imported
lazily, by the bench handler alone.

Settings come from the defaults, then ``--scenario`` (pack layout, margins, performance model),
then ``--config FILE``, then ``UAV_AGENT_*`` environment variables, then ``--connect``/``--gcs``,
``--gcs-system-id``/``--gcs-component-id`` (the one GCS whose replan messages it trusts) and
``--log-format`` (missions/settings.py reads them all).
``onboard run --check`` builds all of that (and reads the signing key) and exits without
opening a link: 0 when the settings are usable, 2 when not.
Exit codes (missions.exit_codes.ExitCode): OK when stopped (SIGTERM/Ctrl-C included);
BAD_INPUT on bad arguments or configuration, the message naming where the value came from, the
field and the value (a listening port another process holds included); LINK when no vehicle
(heartbeat, clock and home) answered within ``--wait``.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

# Only light modules at import time, so `onboard --help` answers before the agent, the
# estimators or the MAVLink dialect load; the handlers import them.
from missions.cli_common import CliParser, add_json_option, add_signing_flags, fail
from missions.exit_codes import ExitCode
from missions.logs import add_log_format_flag
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID, parse_id

if TYPE_CHECKING:
    from missions.performance import PerformanceParams
    from onboard.agent import OnboardAgent
    from onboard.config import AgentConfig

log = logging.getLogger("onboard")

# setting -> the flag of `onboard run` that sets it
FLAGS = {"link.connect": "--connect", "link.gcs": "--gcs",
         "link.gcs_system_id": "--gcs-system-id", "link.gcs_component_id": "--gcs-component-id",
         "link.peers": "--peer", "link.trusted": "--trust", "log_format": "--log-format"}


def build_parser() -> argparse.ArgumentParser:
    p = CliParser(prog="onboard", description="uav-replan onboard agent")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_run(sub)
    _add_bench(sub)
    return p


def _add_run(sub: argparse._SubParsersAction) -> None:
    run = sub.add_parser("run", help="serve one vehicle: estimate, detect, hold, replan, resume",
                         description="Serve one vehicle: estimate, detect, hold, replan, resume.")
    run.add_argument("--connect", metavar="URL",
                     help="vehicle link (default udpin:0.0.0.0:14540; serial: /dev/ttyACM0,921600)")
    run.add_argument("--gcs", metavar="URL", help="a direct GCS link for the replan messages")
    run.add_argument("--gcs-system-id", type=parse_id, metavar="N",
                     help=f"the GCS's MAVLink system id, 1..255: replan requests go to it, "
                          f"statuses and leg budgets count only from it (default "
                          f"{GCS_SYSTEM_ID}; link.gcs_system_id, "
                          f"UAV_AGENT_LINK__GCS_SYSTEM_ID)")
    run.add_argument("--gcs-component-id", type=parse_id, metavar="N",
                     help=f"the GCS's MAVLink component id, 1..255 (default {GCS_COMPONENT_ID}, "
                          f"the GCS daemon's; link.gcs_component_id, "
                          f"UAV_AGENT_LINK__GCS_COMPONENT_ID)")
    run.add_argument("--peer", action="append", metavar="HOST:PORT",
                     help="an address a listening link always answers (repeat; link.peers)")
    run.add_argument("--trust", action="append", metavar="SYSID:COMPID",
                     help="an identity an unsigned listening link also answers (0: any; repeat; "
                          "link.trusted)")
    run.add_argument("--config", type=Path, metavar="FILE",
                     help="YAML settings (UAV_AGENT_* env vars and these flags override it; "
                          "every setting: onboard/data/agent.example.yaml)")
    run.add_argument("--scenario", metavar="NAME", help="scenario name or file (pack, margins)")
    run.add_argument("--wait", type=float, default=15.0, metavar="S",
                     help="how long to wait for the vehicle (wall s)")
    add_signing_flags(run)
    run.add_argument("--check", action="store_true",
                     help="check the settings (config, scenario, signing key, link URLs) and "
                          "exit, 0 if usable and 2 if not, without opening a link")
    run.add_argument("--plain", action="store_true", help="log lines even on a terminal")
    add_log_format_flag(run)
    run.add_argument("-v", "--verbose", action="store_true", help="debug log lines too")


def _add_bench(sub: argparse._SubParsersAction) -> None:
    bench = sub.add_parser("bench", help="fly the simulator in process through each fault and "
                                         "fault-free; print the JSON summary",
                           description="Fly the simulator in process through each fault and "
                                       "fault-free; the summary on stdout, flights on stderr.")
    bench.add_argument("--seeds", type=int, default=4, metavar="N", help="flights per fault type")
    bench.add_argument("--fault-free", type=int, default=20, metavar="N",
                       help="fault-free flights (80 past flights, 3.5 N wind)")
    add_json_option(bench, "the summary")


def _bench(args: argparse.Namespace) -> int:
    """``onboard bench``: the driver from the bench package, or a clear error without it."""
    # The driver flies the simulator, which onboard may not import; this lazy import is the one
    # onboard module allowed to reach the bench package (tests/test_architecture.py).
    try:
        from bench.onboard import flights
    except ModuleNotFoundError as exc:
        if exc.name is None or not BENCH_MODULE.startswith(exc.name):
            raise
        return fail("onboard bench", f"needs the {BENCH_MODULE} module (the onboard "
                                     f"benchmark's flight driver, installed with uav-replan); "
                                     f"it is not importable: {exc}")
    return int(flights.run(args))


BENCH_MODULE = "bench.onboard.flights"  # named in the error above


def build_config(args: argparse.Namespace, env: dict[str, str]
                 ) -> tuple[AgentConfig, PerformanceParams]:
    """The settings (the scenario's defaults, then the file, the environment and the flags) and
    the performance model the agent costs the mission with."""
    from missions.loader import load_scenario
    from missions.performance import PLANNER_ESTIMATE
    from onboard.config import AgentConfig, load_config

    base, params = AgentConfig(), PLANNER_ESTIMATE
    if args.scenario:
        scenario = load_scenario(args.scenario)
        base, params = AgentConfig.from_scenario(scenario), scenario.vehicle.planner_params
    flags: dict[str, tuple[str, object]] = {}
    for name, flag in FLAGS.items():
        value = getattr(args, flag.lstrip("-").replace("-", "_"), None)
        flags[name] = (flag, tuple(value) if isinstance(value, list) else value)
    return load_config(args.config, env=env, flags=flags, base=base), params


def _logging(verbose: bool, rich_console: object | None, log_format: str) -> None:
    from missions.logs import setup_logging

    handler: logging.Handler | None = None
    if rich_console is not None:
        from rich.logging import RichHandler

        handler = RichHandler(console=rich_console, show_path=False)  # type: ignore[arg-type]
        handler.setFormatter(logging.Formatter("%(name)s %(message)s"))
    setup_logging(log_format, level=logging.DEBUG if verbose else logging.INFO, handler=handler)


async def serve(agent: OnboardAgent, *, live: bool, console: object | None = None) -> int:
    """Run until the agent fails or a signal arrives; 0 on a signal."""
    import asyncio  # here, not at the top: --help need not pay for it

    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(sig, stop.set)
    try:
        async with asyncio.TaskGroup() as tg:
            runner = tg.create_task(agent.run(), name="agent")
            view = None
            if live and console is not None:
                from onboard.console import live_view

                view = tg.create_task(live_view(agent.view, console), name="view")  # type: ignore[arg-type]
            waiter = tg.create_task(stop.wait(), name="signals")
            done, _ = await asyncio.wait({runner, waiter}, return_when=asyncio.FIRST_COMPLETED)
            for task in (runner, waiter, view):
                if task is not None and not task.done():
                    task.cancel()
    finally:
        for sig in (signal.SIGTERM, signal.SIGINT):
            loop.remove_signal_handler(sig)
    log.info("event=stopped")
    return ExitCode.OK


def _leaves(group: BaseExceptionGroup) -> list[BaseException]:
    out: list[BaseException] = []
    for exc in group.exceptions:
        out += _leaves(exc) if isinstance(exc, BaseExceptionGroup) else [exc]
    return out


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse: 2 on bad arguments, 0 on --help and --version
        return int(exc.code) if isinstance(exc.code, int) else ExitCode.BAD_INPUT
    if args.command == "bench":
        return _bench(args)
    return _run(args)


def _run(args: argparse.Namespace) -> int:
    """``onboard run``: configuration, link and agent built, then served until a signal."""
    import asyncio  # here, not at the top: --help need not pay for it

    from missions.errors import MissionsError
    from missions.mavlink.ports import PortInUseError
    from missions.mavlink.signing import InsecureKeyFile, load_signing_key
    from onboard.agent import OnboardAgent
    from onboard.link.connection import LinkError
    from onboard.link.vehicle import MavlinkVehicleLink

    try:
        config, params = build_config(args, dict(os.environ))
        key = load_signing_key(args.signing_key_file, allow_insecure=args.allow_insecure_key)
    except InsecureKeyFile as exc:
        return fail("onboard run", str(exc), ExitCode.BAD_INPUT)
    except (MissionsError, ValueError, OSError) as exc:  # ConfigError is a MissionsError
        return fail("onboard run", str(exc), ExitCode.BAD_INPUT)
    if args.check:
        print(f"onboard: settings ok: connect={config.link.connect} gcs={config.link.gcs or '-'} "
              f"period_s={config.period_s:g} pack={config.battery.series_cells}S"
              f"{config.battery.parallel_cells}P signing={'on' if key is not None else 'off'}")
        return ExitCode.OK
    live = sys.stderr.isatty() and not args.plain
    console = None
    if live:
        from rich.console import Console

        console = Console(stderr=True)
    _logging(args.verbose, console, config.log_format)
    try:
        link = MavlinkVehicleLink(config.link, series_cells=config.battery.series_cells,
                                  signing_key=key)
    except PortInUseError as exc:
        field = "link.gcs" if exc.url == config.link.gcs else "link.connect"
        return fail("onboard run", f"{field}: {exc}", ExitCode.BAD_INPUT)
    except OSError as exc:
        return fail("onboard run", f"link.connect {config.link.connect!r}: {exc}",
                    ExitCode.BAD_INPUT)
    agent = OnboardAgent(link, config, params=params, ready_timeout_s=args.wait)
    log.info("event=starting connect=%s gcs=%s sysid=%d compid=%d gcs_ids=%d/%d signing=%s",
             config.link.connect, config.link.gcs or "-", config.link.system_id,
             config.link.component_id, config.link.gcs_system_id, config.link.gcs_component_id,
             "on" if key is not None else "off")
    try:
        return asyncio.run(serve(agent, live=live, console=console))
    except ExceptionGroup as group:
        lost, rest = group.split(LinkError)
        if lost is None or rest is not None:
            raise
        for exc in _leaves(lost):
            log.error("event=no_vehicle error=%s", exc)
        return ExitCode.LINK


if __name__ == "__main__":
    sys.exit(main())
