"""A flight of the real simulator (a process) from shortly before a scenario's fault, the agent
in process, and a pymavlink GCS played by the test. With ``key`` (default: the test key) all
three sign; with ``key=None`` nothing is signed (tests/onboard/integration/test_loopback.py).
The vehicle clock drops to real time while it holds, so a 3 s plan timeout is 3 s."""

from __future__ import annotations

import asyncio
import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from missions.loader import load_scenario
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.signing import SigningKey
from onboard.agent import AgentEvent, OnboardAgent
from onboard.config import AgentConfig
from onboard.link.modes import Autopilot, Mode, decode_mode
from onboard.link.vehicle import MavlinkVehicleLink
from onboard.policy import ActionKind
from tests.hardening.procs import Proc, Procs
from tests.hardening.signed import KEY, client, key_file
from tests.mavlink_sim.live import free_udp_port

# Vehicle seconds. The simulator drops to real time only once HOLD is in; until then, an agent
# that lags its telemetry by 0.15 s wall at speed-up 20 is 3 vehicle seconds behind, and a
# 3 s timeout expired before the hold began. 8 s leaves 0.4 s wall of lag.
PLAN_TIMEOUT_S = 8.0


@dataclass
class Flight:
    companion_port: int = 0
    events: list[AgentEvent] = field(default_factory=list)
    gcs: list[tuple[float, Any]] = field(default_factory=list)  # (wall s, message) at the GCS
    agent: OnboardAgent | None = None

    def first(self, kind: str, action: ActionKind | None = None) -> AgentEvent:
        return next(e for e in self.events if e.kind == kind
                    and (action is None or e.action is action))

    def has(self, kind: str, action: ActionKind | None = None, detail: str | None = None) -> bool:
        return any(e.kind == kind and (action is None or e.action is action)
                   and (detail is None or e.detail == detail) for e in self.events)

    def modes_seen(self) -> list[Mode]:
        return [decode_mode(m.custom_mode, Autopilot.PX4) for _, m in self.gcs
                if m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1]


GcsPlay = Callable[[Any, Any, Flight], None]  # (GCS connection, REPLAN_REQUEST, flight)


def sim_process(procs: Procs, tmp: Path, *, gcs_port: int, companion_port: int,
                key: SigningKey | None = KEY, scenario: str = "default",
                start_at_s: float = 195.0, speedup: float = 10.0) -> Proc:
    """``mavlink-sim run`` sending to the two ports; signed with the test key unless None."""
    signing = ["--signing-key-file", str(key_file(tmp))] if key is not None else []
    return procs.start("sim", [
        "mavlink_sim", "run", "--scenario", scenario, "--autostart", "--start-at",
        str(start_at_s), "--speedup", str(speedup), "--link", f"udpout:127.0.0.1:{gcs_port}",
        "--link", f"udpout:127.0.0.1:{companion_port}", *signing])


def signed_sim(procs: Procs, tmp: Path, *, gcs_port: int, companion_port: int,
               start_at_s: float = 195.0, speedup: float = 10.0) -> Proc:
    return sim_process(procs, tmp, gcs_port=gcs_port, companion_port=companion_port,
                       start_at_s=start_at_s, speedup=speedup)


def fly(procs: Procs, tmp: Path, *, done: Callable[[Flight], bool],
        answer: GcsPlay | None = None, key: SigningKey | None = KEY,
        scenario: str = "default", start_at_s: float = 195.0, speedup: float = 10.0,
        wall_limit_s: float = 30.0,
        gcs_ids: tuple[int, int] = (GCS_SYSTEM_ID, GCS_COMPONENT_ID)) -> Flight:
    """Fly until ``done(flight)`` or ``wall_limit_s``; ``answer`` plays the GCS on the first
    REPLAN_REQUEST (in a thread, with the GCS connection). The GCS is ``gcs_ids`` (system,
    component), and the agent is configured to trust it."""
    if key is not None and key != KEY:
        raise ValueError(f"key {key!r}: the simulator only has the test key's file")
    gcs_port, companion_port = free_udp_port(), free_udp_port()
    # Bound before the simulator starts, and not waited on: the agent must be up before the
    # fault (at speed-up 20, a second of waiting is 20 s of flight).
    gcs = client(f"udpin:127.0.0.1:{gcs_port}", key=key, wait_for_peer=False,
                 system=gcs_ids[0], component=gcs_ids[1])
    sim = sim_process(procs, tmp, gcs_port=gcs_port, companion_port=companion_port, key=key,
                      scenario=scenario, start_at_s=start_at_s, speedup=speedup)
    spec = load_scenario(scenario)
    base = AgentConfig.from_scenario(spec)
    config = dataclasses.replace(
        base, link=dataclasses.replace(base.link, connect=f"udpin:127.0.0.1:{companion_port}",
                                       gcs_system_id=gcs_ids[0], gcs_component_id=gcs_ids[1]),
        policy=dataclasses.replace(base.policy, plan_timeout_s=PLAN_TIMEOUT_S))
    flight = Flight(companion_port=companion_port)

    async def play_gcs() -> None:
        loop = asyncio.get_running_loop()
        next_beat = 0.0
        while True:
            now = loop.time()
            if now >= next_beat:
                gcs.mav.heartbeat_send(6, 8, 0, 0, 4)
                next_beat = now + 1.0
            while (msg := gcs.recv_msg()) is not None:
                if msg.get_type() == "BAD_DATA":
                    continue
                flight.gcs.append((loop.time(), msg))
                if msg.get_type() == "REPLAN_REQUEST" and answer is not None:
                    if sum(m.get_type() == "REPLAN_REQUEST" for _, m in flight.gcs) == 1:
                        await asyncio.to_thread(answer, gcs, msg, flight)
            await asyncio.sleep(0.002)

    async def main() -> None:
        link = MavlinkVehicleLink(config.link, series_cells=config.battery.series_cells,
                                  signing_key=key)
        agent = OnboardAgent(link, config, params=spec.vehicle.planner_params,
                             observer=flight.events.append, ready_timeout_s=15.0)
        flight.agent = agent
        loop = asyncio.get_running_loop()
        async with asyncio.TaskGroup() as tg:
            tasks = [tg.create_task(agent.run()), tg.create_task(play_gcs())]
            deadline = loop.time() + wall_limit_s
            while not done(flight) and loop.time() < deadline:
                await asyncio.sleep(0.05)
            for t in tasks:
                t.cancel()

    try:
        asyncio.run(main())
    finally:
        gcs.close()
        sim.stop()
    assert done(flight), f"flight did not get there; events: {flight.events}\n" \
                         f"sim: {sim.text()[-1500:]}"
    return flight
