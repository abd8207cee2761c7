"""``mavlink-sim run``: the composition root (arguments -> SimConfig -> service -> outcome).

Exit codes (missions.exit_codes.ExitCode): OK when done (SIGTERM/Ctrl-C included), BAD_INPUT
on bad arguments or settings, a malformed scenario or a ``udpin`` port another process holds.
Settings: defaults < ``--config`` < ``UAV_SIM_*`` < flags (mavlink_sim.settings).
At exit every vehicle's outcome is printed as one JSON line and written to --outcome.
"""

from __future__ import annotations

import argparse
import json
import logging
import signal
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

# Only light modules at import time, so `mavlink-sim --help` answers before the physics, the
# battery and the MAVLink dialect load; the handler imports them.
from missions.cli_common import CliParser, add_signing_flags, fail
from missions.exit_codes import ExitCode
from missions.logs import add_log_format_flag
from missions.flavour import Flavour
from mavlink_sim.ports import COMPANION_PORT, GCS_PORT

if TYPE_CHECKING:
    from mavlink_sim.config import SimConfig
    from mavlink_sim.settings import SimSettings
    from mavlink_sim.vehicle.records import Outcome

log = logging.getLogger("mavlink_sim")


def build_parser() -> argparse.ArgumentParser:
    p = CliParser(prog="mavlink-sim", description="A simulated PX4 or ArduPilot vehicle (one or "
                  "many) that speaks MAVLink 2 over UDP: the loopback stand-in for hardware.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    run = sub.add_parser("run", help="serve a simulated vehicle over MAVLink 2 / UDP",
                         description="Serve simulated vehicles over MAVLink 2 / UDP; at exit "
                                     "each one's outcome is one JSON line on stdout.")
    run.add_argument("--config", type=Path, default=None, metavar="FILE",
                     help="YAML settings (UAV_SIM_* variables and these flags override it)")
    run.add_argument("--scenario", default=None, help="scenario name or YAML file (default "
                                                       "default)")
    run.add_argument("--speedup", type=float, default=None,
                     help="vehicle clock / wall clock (real time while holding)")
    run.add_argument("--start-at", type=float, default=None, metavar="S",
                     help="fly the scenario's mission headless to S s of flight, then go live")
    run.add_argument("--stagger", type=float, default=None, metavar="S",
                     help="with --vehicles and --start-at: vehicle N starts (N-1)*S s earlier "
                          "in its flight, so a scripted fault reaches them S s apart")
    run.add_argument("--seed", type=int, default=None, metavar="N",
                     help="seed of the gusts (vehicle N uses seed + N - 1)")
    run.add_argument("--flavour", choices=[f.value for f in Flavour], default=None,
                     help="which autopilot to behave as (mission numbering, modes)")
    run.add_argument("--autostart", action="store_true", default=None,
                     help="upload the scenario's mission to itself, arm, take off and fly it")
    run.add_argument("--vehicles", type=int, default=None, metavar="N",
                     help="sysids 1..N in one process")
    run.add_argument("--gcs-port", type=int, default=None, metavar="PORT",
                     help=f"UDP port of the ground-station link (default {GCS_PORT})")
    run.add_argument("--companion-port", type=int, default=None, metavar="PORT",
                     help=f"UDP port of the onboard agent's link (default {COMPANION_PORT})")
    run.add_argument("--link", action="append", default=None, metavar="URL",
                     help="udpout:HOST:PORT or udpin:HOST:PORT, optionally ,policy="
                          "require_signed|accept_unsigned (with a signing key); replaces the "
                          "default links")
    add_signing_flags(run)
    run.add_argument("--log", type=Path, default=None, metavar="FILE",
                     help="truth log (JSON lines)")
    run.add_argument("--outcome", type=Path, default=None, metavar="FILE",
                     help="outcome record (JSON lines, as printed on stdout)")
    run.add_argument("--until", type=float, default=None, metavar="S",
                     help="stop at this vehicle time")
    run.add_argument("--exit-on-end", action="store_true", default=None,
                     help="stop once every vehicle has landed or failed")
    run.add_argument("--gust-sigma", type=float, default=None, metavar="M/S",
                     help="gust strength, m/s (default 0.3)")
    run.add_argument("-v", "--verbose", action="store_true", help="debug log lines too")
    add_log_format_flag(run)
    return p


# Setting -> (its flag, the argparse destination).
FLAGS = {"scenario": ("--scenario", "scenario"), "speedup": ("--speedup", "speedup"),
         "start_at_s": ("--start-at", "start_at"), "stagger_s": ("--stagger", "stagger"),
         "seed": ("--seed", "seed"), "flavour": ("--flavour", "flavour"),
         "autostart": ("--autostart", "autostart"), "vehicles": ("--vehicles", "vehicles"),
         "gcs_port": ("--gcs-port", "gcs_port"),
         "companion_port": ("--companion-port", "companion_port"),
         "links": ("--link", "link"), "until_s": ("--until", "until"),
         "exit_on_end": ("--exit-on-end", "exit_on_end"),
         "gust_sigma_m_s": ("--gust-sigma", "gust_sigma"),
         "log_format": ("--log-format", "log_format")}


def settings_from(args: argparse.Namespace) -> SimSettings:
    """The settings: defaults < ``--config`` < ``UAV_SIM_*`` < the flags given."""
    import os

    from mavlink_sim.settings import load_sim_settings

    flags: dict[str, tuple[str, object]] = {}
    for name, (flag, dest) in FLAGS.items():
        value = getattr(args, dest)
        flags[name] = (flag, tuple(value) if isinstance(value, list) else value)
    return load_sim_settings(args.config, os.environ, flags=flags)


def config_from(args: argparse.Namespace, settings: SimSettings | None = None) -> SimConfig:
    from missions.loader import load_scenario
    from missions.mavlink.signing import load_signing_key
    from mavlink_sim.config import SimConfig

    s = settings if settings is not None else settings_from(args)
    scenario = load_scenario(s.scenario)
    return SimConfig(
        scenario=scenario, seed=s.seed, speedup=s.speedup, start_at_s=s.start_at_s,
        stagger_s=s.stagger_s,
        flavour=Flavour(s.flavour), autostart=s.autostart, vehicles=s.vehicles,
        gcs_port=s.gcs_port, companion_port=s.companion_port, links=s.links,
        log_path=args.log, outcome_path=args.outcome, until_s=s.until_s,
        exit_on_end=s.exit_on_end, gust_sigma_m_s=s.gust_sigma_m_s,
        signing_key=load_signing_key(args.signing_key_file,
                                     allow_insecure=args.allow_insecure_key),
    )


async def _run(config: SimConfig) -> list[Outcome]:
    import asyncio  # here, not at the top: --help need not pay for it

    from mavlink_sim.server import build, serve

    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(sig, stop.set)
    endpoints = await build(config)
    for ep in endpoints:
        where = ", ".join(f"{lk.spec.name} {lk.spec.url} from {lk.local_address[1]}"
                          for lk in ep.links)
        log.info("vehicle %d (%s) ready: %s", ep.system_id, config.flavour.value, where)
    return await serve(config, stop=stop, endpoints=endpoints)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code) if isinstance(exc.code, int) else ExitCode.BAD_INPUT
    from missions.errors import MissionsError
    from missions.logs import setup_logging

    try:
        settings = settings_from(args)
    except MissionsError as exc:  # ConfigError among them: names the file, variable or flag
        return fail("mavlink-sim run", str(exc))
    if not logging.getLogger().handlers:  # as logging.basicConfig: an embedding caller's stay
        setup_logging(settings.log_format,
                      level=logging.DEBUG if args.verbose else logging.INFO)
    import asyncio  # here, not at the top: --help need not pay for it

    from missions.mavlink.ports import PortInUseError
    from missions.mavlink.signing import InsecureKeyFile

    try:
        config = config_from(args, settings)
    except InsecureKeyFile as exc:
        return fail("mavlink-sim run", str(exc))
    except (MissionsError, ValueError, OSError) as exc:
        return fail("mavlink-sim run", str(exc))
    try:
        outcomes = asyncio.run(_run(config))
    except PortInUseError as exc:
        return fail("mavlink-sim run", str(exc))
    lines = [json.dumps({"system_id": k + 1, **o.as_json()}) for k, o in enumerate(outcomes)]
    for line in lines:
        print(line, flush=True)
    if config.outcome_path is not None:
        config.outcome_path.parent.mkdir(parents=True, exist_ok=True)
        config.outcome_path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return ExitCode.OK
