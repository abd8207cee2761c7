"""`gcs serve` and `gcs upload`: arguments and config in, link, planner pool and daemon built
(their arguments are in gcs.cli.serve, which imports none of this).

Exit codes (missions.exit_codes): OK when done; BAD_INPUT on bad arguments, config or mission
file, or a listening port another process holds; LINK when the vehicle did not answer or the
upload could not be verified.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import logging
import multiprocessing
import os
import signal
import sys
from collections.abc import Awaitable, Callable
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor

from gcs.config import GcsConfig, load_config
from gcs.daemon import DaemonSettings, GcsDaemon
from gcs.link import Dispatcher, MavLink, Router, Target, UploadError
from gcs.link.connection import DEFAULT_PEERS
from gcs.link.heartbeat import send_heartbeats
from gcs.procs import pool_kwargs
from gcs.services.original import mission_from_file, prepare
from gcs.services.planjob import warm_up
from gcs.services.preflight import PreflightResult, VehicleNotFound, preflight, wait_for_vehicle
from gcs.services.situation import PlanSettings
from gcs.services.store import MissionStore
from gcs.services.vehicles import VehicleRegistry
from gcs.services.watchdog import Watchdog
from missions.cli_common import fail, json_on_stdout, write_json
from missions.exit_codes import ExitCode
from missions.items import Flavour
from missions.loader import load_scenario
from missions.mavlink.ports import PortInUseError
from missions.mavlink.signing import InsecureKeyFile, SigningKey, load_signing_key
from missions.mavlink.rtt import RttSettings
from missions.mavlink.transfer import ProtocolTimeouts
from missions.plan_items import original_mission
from missions.scenario import Scenario

log = logging.getLogger(__name__)

# setting -> the flag that sets it, for every flag of serve, upload and start that is a setting
FLAGS = {"connect": "--connect", "scenario": "--scenario", "flavour": "--flavour",
         "state_dir": "--state-dir", "system_id": "--system-id",
         "component_id": "--component-id", "solver": "--solver", "mods": "--mods",
         "seed": "--seed", "deadline_s": "--deadline", "margin_frac": "--margin",
         "workers": "--workers", "log_format": "--log-format", "peers": "--peer",
         "trusted": "--trust"}


def signing_key(args: argparse.Namespace) -> SigningKey | None:
    """The configured key (flag, else environment), or None (each link then warns that it runs
    unsigned); exit 2 on a bad key file or one that group or others may read."""
    from gcs.cli import ArgumentError

    try:
        return load_signing_key(args.signing_key_file, allow_insecure=args.allow_insecure_key)
    except InsecureKeyFile as exc:
        raise ArgumentError(str(exc)) from exc  # `gcs serve: error: ...`
    except (OSError, ValueError) as exc:
        raise ArgumentError(f"signing key: {exc}") from exc


def config_from(args: argparse.Namespace) -> GcsConfig:
    """The settings: defaults < ``--config`` < ``UAV_GCS_*`` < the flags the command has."""
    flags: dict[str, tuple[str, object]] = {}
    for name, flag in FLAGS.items():
        value = getattr(args, name, None)
        if name == "connect" and isinstance(value, str):  # gcs start: one link
            value = [value]
        flags[name] = (flag, tuple(value) if isinstance(value, list) else value)
    return load_config(args.config, os.environ, flags=flags)


def setup_logging(handler: logging.Handler | None = None, log_format: str = "auto") -> None:
    """stderr lines (``log_format``: text, journal or auto), or ``handler`` as it is."""
    from missions.logs import setup_logging as setup

    setup(log_format, handler=handler)


def _router(config: GcsConfig, key: SigningKey | None = None) -> Router:
    """One link per ``connect`` URL; exit 2 naming the URL if one cannot be opened (a port in
    use, a serial device that is not there)."""
    dispatcher = Dispatcher()
    links: list[MavLink] = []
    peers = DEFAULT_PEERS.with_configured(addresses=config.peers, identities=config.trusted)
    for k, url in enumerate(config.connect):
        try:
            links.append(MavLink(url, dispatcher=dispatcher, source_system=config.system_id,
                                 source_component=config.component_id, signing_key=key,
                                 link_id=1 + k, peer_policy=peers))
        except OSError as exc:
            for link in links:
                link.close()
            if isinstance(exc, PortInUseError):
                raise  # gcs.cli.main: exit 2 naming the port
            from gcs.cli import ArgumentError

            raise ArgumentError(f"connect {url!r}: {exc}") from exc
    return Router(links, dispatcher)


def plan_settings(config: GcsConfig, scenario: Scenario) -> PlanSettings:
    r = scenario.replanning
    return PlanSettings(
        solver=config.solver, mods=config.mods, seed=config.seed,
        deadline_s=config.deadline_s if config.deadline_s is not None else r.deadline_s,
        margin_frac=config.margin_frac if config.margin_frac is not None else r.gcs_margin_frac,
        round_trip_s=config.round_trip_s if config.round_trip_s is not None else r.round_trip_s)


def _timeouts(config: GcsConfig) -> ProtocolTimeouts:
    return ProtocolTimeouts(
        rtt=RttSettings(initial_rto_s=config.initial_rto_s, min_rto_s=config.min_rto_s,
                        max_rto_s=config.max_rto_s),
        transfer_timeout_s=config.upload_timeout_s)


def make_executor(config: GcsConfig, scenario: Scenario | None = None) -> Executor:
    """Planner workers, started and warmed now so the first request pays no imports (nor, with
    the scenario, the cold build of its environment's visibility graph)."""
    if config.executor == "thread":
        return ThreadPoolExecutor(max_workers=config.workers, thread_name_prefix="planner")
    pool = ProcessPoolExecutor(max_workers=config.workers,
                               mp_context=multiprocessing.get_context("spawn"), **pool_kwargs())
    env = scenario.environment if scenario is not None else None
    for f in [pool.submit(warm_up, env) for _ in range(config.workers)]:
        f.result()
    return pool


async def _until_cancelled(main: Awaitable[None]) -> None:
    """Run ``main``; SIGINT, SIGTERM and SIGHUP cancel it, so every task shuts down in order and
    ``serve`` then stops its planner workers (a closed terminal must not orphan them)."""
    task = asyncio.ensure_future(main)
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        with contextlib.suppress(NotImplementedError, RuntimeError):
            loop.add_signal_handler(sig, task.cancel)
    try:
        await task
    except asyncio.CancelledError:
        if not task.cancelled():
            raise


def serve(args: argparse.Namespace) -> int:
    config = config_from(args)
    scenario = load_scenario(config.scenario)
    settings = plan_settings(config, scenario)
    views: list[Callable[[GcsDaemon], Awaitable[None]]] = []
    if sys.stdout.isatty() and not args.plain:
        from gcs.services.console import terminal_view

        handler, view = terminal_view()
        setup_logging(handler)
        views.append(view)
    else:
        setup_logging(log_format=config.log_format)
    key = signing_key(args)
    router = _router(config, key)
    executor = make_executor(config, scenario)
    try:
        daemon = GcsDaemon(
            router=router, scenario=scenario, plan_settings=settings, executor=executor,
            store=MissionStore(config.state_path()),
            settings=DaemonSettings(
                system_id=config.system_id, component_id=config.component_id,
                flavour=Flavour(config.flavour) if config.flavour else None,
                workers=config.workers, heartbeat_period_s=config.heartbeat_period_s,
                vehicle_timeout_s=config.vehicle_timeout_s, timeouts=_timeouts(config)))
        asyncio.run(_until_cancelled(daemon.run(*views)))
    finally:
        router.close()
        executor.shutdown(wait=True, cancel_futures=True)
    return ExitCode.OK


async def _upload(config: GcsConfig, args: argparse.Namespace, scenario: Scenario,
                  router: Router) -> tuple[PreflightResult, Flavour]:
    registry = VehicleRegistry(timeout_s=config.vehicle_timeout_s)
    Watchdog(registry, router.dispatcher)  # fills the registry from heartbeats
    async with asyncio.TaskGroup() as tg:
        background = [tg.create_task(link.run()) for link in router.links]
        background.append(tg.create_task(
            send_heartbeats(router, period_s=config.heartbeat_period_s)))
        try:
            await wait_for_vehicle(registry, args.vehicle, timeout_s=args.wait)
            vehicle = registry.get(args.vehicle)
            assert vehicle is not None
            flavour = Flavour(config.flavour) if config.flavour else vehicle.flavour
            planned = (mission_from_file(args.mission, scenario.environment)
                       if args.mission is not None else original_mission(scenario))
            settings = plan_settings(config, scenario)
            result = await preflight(
                router, registry=registry, store=MissionStore(config.state_path()),
                prepared=prepare(planned, scenario, flavour), scenario_name=scenario.name,
                system_id=args.vehicle, flavour=flavour,
                target=Target(system_id=args.vehicle, component_id=vehicle.autopilot_component,
                              source_system=config.system_id,
                              source_component=config.component_id, flavour=flavour,
                              timeouts=_timeouts(config)),
                margin_frac=max(settings.margin_frac, scenario.replanning.agent_margin_frac))
        finally:
            for task in background:
                task.cancel()
    return result, flavour


def _leaf(exc: BaseException) -> BaseException:
    """The first real error inside the groups a TaskGroup wraps it in."""
    while isinstance(exc, BaseExceptionGroup) and exc.exceptions:
        exc = exc.exceptions[0]
    return exc


def upload(args: argparse.Namespace) -> int:
    config = config_from(args)
    scenario = load_scenario(config.scenario)
    setup_logging(log_format=config.log_format)
    router = _router(config, signing_key(args))
    try:
        result, flavour = asyncio.run(_upload(config, args, scenario, router))
    except (VehicleNotFound, UploadError, ExceptionGroup) as exc:
        err = _leaf(exc)
        if isinstance(err, VehicleNotFound):  # the wording gcs start has, with the links
            return fail("gcs upload", f"{err} on {', '.join(config.connect)}", ExitCode.LINK)
        if isinstance(err, UploadError):
            return fail("gcs upload", f"upload to vehicle {args.vehicle} failed: {err}",
                        ExitCode.LINK)
        raise
    finally:
        router.close()
    up = result.upload
    out = {"vehicle": args.vehicle, "flavour": flavour.value, "scenario": scenario.name,
           "mission": str(args.mission) if args.mission else "original", "items": len(up.rows),
           "crc32": f"{up.crc32:08x}", "attempts": up.attempts, "upload_s": up.upload_s,
           "readback_s": up.readback_s, "legs": result.legs,
           "leg_budgets_acked": result.legs_acked}
    if args.json is not None:
        write_json(out, args.json)
    if not json_on_stdout(args):
        acked = "acknowledged" if result.legs_acked else "NOT acknowledged (no agent answered)"
        print(f"vehicle {args.vehicle}: {len(up.rows)} items uploaded and verified "
              f"(crc32 {up.crc32:08x}, {flavour.value}); {result.legs} leg budgets {acked}")
    return ExitCode.OK
