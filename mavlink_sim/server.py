"""The asyncio service: one task per concern for each vehicle, all owned by one TaskGroup.

Per vehicle: the physics stepper (vehicle clock: ``speedup`` times wall time, real time while
holding; it publishes a snapshot after every physics step), the telemetry sender (streams due
in vehicle time, events at once), the heartbeat (1 Hz wall), the mission-protocol ticker (wall
time, for its timeouts) and one receiver per link. ``serve`` returns when ``stop`` is set (the
CLI sets it on SIGTERM/SIGINT), at ``until_s``, or once every flight ended if ``exit_on_end``.
"""

from __future__ import annotations

import asyncio
import logging
import math
import time
from dataclasses import dataclass

from mavlink_sim.clock import SimClock
from mavlink_sim.config import SimConfig
from mavlink_sim.endpoint.links import LinkSpec, UdpLink
from mavlink_sim.endpoint.vehicle_endpoint import VehicleEndpoint
from mavlink_sim.headless import autostart, fly, new_vehicle
from mavlink_sim.plan import original_rows
from mavlink_sim.truth_log import TruthLog
from mavlink_sim.vehicle.records import Event, Outcome, Snapshot
from mavlink_sim.vehicle.world import world_for

log = logging.getLogger(__name__)
HEARTBEAT_PERIOD_S = 1.0
MISSION_TICK_S = 0.05
MAX_STEPS_PER_TICK = 400
OUTBOX_LIMIT = 2000


@dataclass(slots=True)
class Running:
    """What a live service exposes (tests, the benchmark): endpoints and their links."""

    endpoints: list[VehicleEndpoint]
    stop: asyncio.Event


def _log_for(config: SimConfig, system_id: int) -> TruthLog | None:
    if config.log_path is None:
        return None
    path = config.log_path
    if config.vehicles > 1:
        path = path.with_name(f"{path.stem}.{system_id}{path.suffix}")
    path.parent.mkdir(parents=True, exist_ok=True)
    return TruthLog(path.open("w", encoding="utf-8", buffering=1 << 16))


async def build(config: SimConfig) -> list[VehicleEndpoint]:
    """Vehicles (fast-forwarded to --start-at if asked), their open links and endpoints."""
    endpoints = []
    unix_start_us = int(time.time() * 1e6)
    world = world_for(config.scenario, gust_sigma_m_s=config.gust_sigma_m_s)
    for system_id in config.system_ids():
        vehicle = new_vehicle(config.scenario, seed=config.seed + system_id - 1,
                              flavour=config.flavour, world=world)
        truth = _log_for(config, system_id)
        try:
            links = await _open_links(config.link_specs(system_id))
        except BaseException:
            if truth is not None:
                truth.close()
            _close(endpoints)  # a port in use: what this call opened so far is closed again
            raise
        ep = VehicleEndpoint(vehicle, system_id=system_id, flavour=config.flavour, links=links,
                             unix_start_us=unix_start_us, truth_log=truth,
                             signing_key=config.signing_key)
        if config.autostart or config.start_at_s is not None:
            ep.load_mission(original_rows(config.scenario, config.flavour))
            autostart(vehicle, config.scenario, config.flavour)
            start_at_s = config.start_at_for(system_id)
            if start_at_s:
                fly(vehicle, until_s=start_at_s, dt_s=config.physics_dt_s, log=truth)
            vehicle.drain_events()
        endpoints.append(ep)
    return endpoints


async def _open_links(specs: list[LinkSpec]) -> list[UdpLink]:
    """Every link open, or none: a link that fails closes the ones opened before it."""
    links: list[UdpLink] = []
    try:
        for spec in specs:
            links.append(await UdpLink(spec).open())
    except BaseException:
        for link in links:
            link.close()
        raise
    return links


async def _stepper(ep: VehicleEndpoint, config: SimConfig, outbox: asyncio.Queue[
        tuple[Snapshot, list[Event]]], stop: asyncio.Event) -> None:
    loop = asyncio.get_running_loop()
    clock = SimClock(speedup=config.speedup)
    dt = config.physics_dt_s
    vehicle = ep.vehicle
    last = next_at = loop.time()
    carry = 0.0
    while True:
        # Wake when the next physics step is due (at least every tick_s): at speed-up 1 that is
        # 10 Hz, not 100, which matters with twenty vehicles in one process.
        rate = clock.vehicle_dt_s(1.0, holding=vehicle.holding)
        next_at += max(config.tick_s, (dt - carry) / rate if rate > 0 else config.tick_s)
        await asyncio.sleep(max(0.0, next_at - loop.time()))
        now = loop.time()
        carry += clock.vehicle_dt_s(now - last, holding=vehicle.holding)
        last = now
        steps = 0
        while carry >= dt and steps < MAX_STEPS_PER_TICK:
            vehicle.step(dt)
            carry -= dt
            steps += 1
            events = vehicle.drain_events()
            if ep.truth_log is not None:
                ep.truth_log.observe(vehicle, events)
            await outbox.put((vehicle.snapshot(), events))
            if config.until_s is not None and vehicle.time_s >= config.until_s:
                stop.set()
                return
        if steps == MAX_STEPS_PER_TICK:
            carry = min(carry, dt)  # the CPU is behind: lose time rather than burst
        if next_at < now - 1.0:
            next_at = now
        if config.exit_on_end and vehicle.ended:
            stop.set()


async def _telemetry(ep: VehicleEndpoint, outbox: asyncio.Queue[tuple[Snapshot, list[Event]]]
                     ) -> None:
    while True:
        snapshot, events = await outbox.get()
        ep.publish(snapshot, events)


async def _heartbeat(ep: VehicleEndpoint) -> None:
    loop = asyncio.get_running_loop()
    next_at = loop.time()
    while True:
        ep.heartbeat()
        next_at += HEARTBEAT_PERIOD_S
        await asyncio.sleep(max(0.0, next_at - loop.time()))


async def _mission_ticker(ep: VehicleEndpoint) -> None:
    loop = asyncio.get_running_loop()
    while True:
        await asyncio.sleep(MISSION_TICK_S)
        ep.tick(loop.time())


async def _receiver(ep: VehicleEndpoint, link: UdpLink) -> None:
    loop = asyncio.get_running_loop()
    while True:
        data, address = await link.inbox.get()
        ep.on_datagram(link, data, loop.time(), address=(str(address[0]), int(address[1])))


async def _ended(endpoints: list[VehicleEndpoint], stop: asyncio.Event) -> None:
    while not all(ep.vehicle.ended for ep in endpoints):
        await asyncio.sleep(0.05)
    stop.set()


async def serve(config: SimConfig, *, stop: asyncio.Event | None = None,
                endpoints: list[VehicleEndpoint] | None = None) -> list[Outcome]:
    """Run until ``stop``; return each vehicle's outcome (logs flushed and closed)."""
    stop = stop or asyncio.Event()
    endpoints = endpoints if endpoints is not None else await build(config)
    try:
        async with asyncio.TaskGroup() as tg:
            tasks: list[asyncio.Task[None]] = []
            for ep in endpoints:
                outbox: asyncio.Queue[tuple[Snapshot, list[Event]]] = asyncio.Queue(OUTBOX_LIMIT)
                tasks += [tg.create_task(_stepper(ep, config, outbox, stop)),
                          tg.create_task(_telemetry(ep, outbox)),
                          tg.create_task(_heartbeat(ep)),
                          tg.create_task(_mission_ticker(ep))]
                tasks += [tg.create_task(_receiver(ep, link)) for link in ep.links]
            if config.exit_on_end:
                tasks.append(tg.create_task(_ended(endpoints, stop)))
            await stop.wait()
            for task in tasks:
                task.cancel()
    finally:
        outcomes = _finish(endpoints)
    return outcomes


def _finish(endpoints: list[VehicleEndpoint]) -> list[Outcome]:
    outcomes = []
    for ep in endpoints:
        outcome = ep.vehicle.outcome()
        outcomes.append(outcome)
        if ep.truth_log is not None:
            ep.truth_log.write_outcome(outcome)
            ep.truth_log.close()
        for link in ep.links:
            link.close()
    return outcomes


def _close(endpoints: list[VehicleEndpoint]) -> None:
    """Links and logs closed, no outcome written (the service never ran)."""
    for ep in endpoints:
        if ep.truth_log is not None:
            ep.truth_log.close()
        for link in ep.links:
            link.close()


def effective_speedup(vehicle_s: float, wall_s: float) -> float:
    return vehicle_s / wall_s if wall_s > 0 else math.inf
