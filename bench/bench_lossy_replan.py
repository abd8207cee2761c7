"""The whole replan path through the impairment proxy: success rate and latency against loss.

Run: .venv/bin/python bench/bench_lossy_replan.py [--n 50] [--levels 0,10,20,30,40,50]
     [--radio] [--radio-n N] [--seed 1] [--gap-s 3.5] [--out out/] [--tag T]
     (also: bench/bench_lossy.py --whole ...)

Per loss level, one asyncio loop in one process runs:
- the simulator (mavlink_sim.server.serve, in process so the bench can read its truth): the
  default scenario without its scripted fault, flown from 40 s at speed-up 1, with its GCS and
  companion links each sent through its own ImpairmentProxy (the same loss each way);
  ``--radio`` adds one more run in which the GCS link is the telemetry radio (300 ms one way,
  10% loss, 57,600 bit/s each way) and the companion link is a clean wire, as on a vehicle
  whose companion computer is cabled to its autopilot;
- the GCS daemon (GcsDaemon, planner workers in a process pool) on the proxied GCS link, its
  store holding the original mission (which the simulator flies from the start);
- the onboard agent (OnboardAgent on MavlinkVehicleLink) on the proxied companion link.
REPLAN_REQUEST and REPLAN_STATUS go through the simulator's router, so each crosses two lossy
links (about 51% loss end to end at 30% per link).

A trial: the bench hands the agent a Health with a new fault (its latest estimate, re-stamped at
the vehicle clock and position); from there everything is the agent's and the GCS's own code:
HOLD, REPLAN_REQUEST (re-sent every second until a status), plan, upload (whole-upload retries,
read back), REPLAN_STATUS (kept alive; a final one repeated for 3 s), the agent's download and
count/CRC32 check, MISSION_SET_CURRENT, MISSION mode. Latency: from the trigger to the agent's
MISSION mode command being acknowledged (p50/p95 over every replan that resumed, late or
not). A replan resumes when the agent flies the new mission before its own wait for a plan runs
out, and the simulator then flies (truth) the mission whose CRC32 the GCS uploaded; the table
also counts those resumed within the planner deadline + 10 s. Each trial records the agent's
wait for a plan (``plan_timeout_s`` stretched by ``transfer_budget_s`` of its mission at the
round trip it measured to the GCS) and the GCS's service bound (the planning deadline plus
``transfer_budget_s`` of the planned rows at the vehicle's measured round trip) when the
request is made, so the table shows both scaling with the round trip. Throughout, a monitor reads
the simulator every 10 ms: whenever it is in MISSION mode its mission must be the original or a
complete planned one (the CRC32 of a plan the GCS made); anything else (a partial or mixed
mission) counts as a violation. After a failed trial (RTL) the bench, not the agent, puts the
vehicle back in MISSION mode on whatever it holds once the GCS is idle, so the trials go on.
The agent's own battery-shortfall trigger is kept out of the way (min_replan_interval_s 1e9).

Settings: the shipped ones throughout. The mission-protocol client's (``ProtocolTimeouts()``:
the measured retransmission timeout) on the GCS and in the agent, the agent's command
timeouts (``CommandTimeouts()``) and plan timeout (``PolicyConfig().plan_timeout_s``, stretched
as above), the simulator's own (PX4's) mission-protocol timers.
Between trials the bench waits --gap-s (> the 3 s final-status repeat, see the README).
Prints a table, writes out/bench_lossy_replan.json.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")

import argparse  # noqa: E402
import asyncio  # noqa: E402
import contextlib  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import logging  # noqa: E402
import math  # noqa: E402
import multiprocessing  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from dataclasses import dataclass, field  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs.daemon import DaemonSettings, GcsDaemon  # noqa: E402
from gcs.link import Dispatcher, MavLink, Router  # noqa: E402
from missions.mavlink.replan import ReplanState  # noqa: E402
from gcs.services.original import prepare  # noqa: E402
from missions.plan_items import original_mission  # noqa: E402
from gcs.services.planjob import warm_up  # noqa: E402
from gcs.services.situation import PlanSettings  # noqa: E402
from gcs.services.uploader import TRANSFER_FLOOR_S  # noqa: E402
from gcs.services.store import MissionRecord, MissionStore  # noqa: E402
from mavlink_sim.config import SimConfig  # noqa: E402
from mavlink_sim.impair.proxy import Impairment, ImpairmentProxy  # noqa: E402
from mavlink_sim.vehicle.records import FlightMode  # noqa: E402
from mavlink_sim.server import build, serve  # noqa: E402
from missions.items import Flavour, rows_crc32  # noqa: E402
from missions.loader import load_scenario  # noqa: E402
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID  # noqa: E402
from missions.mavlink.rtt import transfer_budget_s  # noqa: E402
from missions.mavlink.transfer import ProtocolTimeouts  # noqa: E402
from missions.scenario import FaultType  # noqa: E402
from onboard.agent import AgentEvent, OnboardAgent  # noqa: E402
from onboard.config import AgentConfig  # noqa: E402
from onboard.link.commands import CommandTimeouts  # noqa: E402
from onboard.link.vehicle import MavlinkVehicleLink  # noqa: E402
from onboard.policy import FaultReport, Phase, PolicyConfig  # noqa: E402
from missions.exit_codes import ExitCode  # noqa: E402
from tests.gcs.fakes import free_udp_port  # noqa: E402

MISSION_TIMEOUTS = ProtocolTimeouts()  # the shipped mission-protocol settings
COMMANDS = CommandTimeouts()  # the agent's shipped command timeouts
START_AT_S = 40.0
RADIO = Impairment(drop_p=0.10, delay_ms=300.0, rate_bps=57_600.0)  # telemetry radio, each way


@dataclass
class Trial:
    index: int
    request_id: int = 0
    ok: bool = False
    latency_s: float = math.nan
    outcome: str = ""
    truth_crc_ok: bool = False
    agent_wait_s: float = math.nan  # the agent's wait for a plan when it asked
    gcs_bound_s: float = math.nan  # the GCS's service bound for the plan it uploaded
    agent_rtt_s: float = math.nan  # the agent's measured round trip to the GCS when it asked
    gcs_rtt_s: float = math.nan  # the GCS's measured round trip to the vehicle when it planned
    phases_s: dict[str, float] = field(default_factory=dict)  # agent events, from the trigger
    events: list[str] = field(default_factory=list)  # a failed trial's agent events
    gcs_status: str = ""  # the GCS's final status for the request, with its reason


@dataclass
class Level:
    loss: float
    n: int
    deadline_s: float
    profile: str = "loopback"
    trials: list[Trial] = field(default_factory=list)
    violations: int = 0
    checks: int = 0
    violation_samples: list[str] = field(default_factory=list)
    proxy: dict[str, Any] = field(default_factory=dict)
    wall_s: float = 0.0

    def summary(self) -> dict[str, Any]:
        # Latency over every replan that ended resumed (in time or late), not only the
        # successes: a percentile of the successes alone would hide the slow tail.
        lat = sorted(t.latency_s for t in self.trials if t.ok)
        done = [t for t in self.trials if t.ok]
        quick = [t for t in done if t.latency_s <= self.deadline_s + 10.0]
        return {
            "profile": self.profile, "loss": self.loss, "n": len(self.trials),
            "ok": len(done), "within_10_s": len(quick),
            "success_rate": len(done) / len(self.trials) if self.trials else math.nan,
            "agent_wait_s": _range(t.agent_wait_s for t in self.trials),
            "gcs_bound_s": _range(t.gcs_bound_s for t in self.trials),
            "agent_rtt_s": _range(t.agent_rtt_s for t in self.trials),
            "p50_s": _pct(lat, 0.5), "p95_s": _pct(lat, 0.95), "max_s": lat[-1] if lat else None,
            "limit_s": self.deadline_s + 10.0, "violations": self.violations,
            "checks": self.checks, "wall_s": round(self.wall_s, 1),
            "outcomes": _count(t.outcome for t in self.trials)}


def _pct(values: list[float], q: float) -> float | None:
    if not values:
        return None
    k = max(0, min(len(values) - 1, math.ceil(q * len(values)) - 1))
    return round(values[k], 3)


def _range(values: Any) -> tuple[float, float] | None:
    got = [v for v in values if math.isfinite(v)]
    return (round(min(got), 2), round(max(got), 2)) if got else None


def _count(items: Any) -> dict[str, int]:
    out: dict[str, int] = {}
    for x in items:
        out[x] = out.get(x, 0) + 1
    return out


async def _wait(pred: Any, timeout_s: float, poll_s: float = 0.02) -> bool:
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout_s
    while loop.time() < end:
        if pred():
            return True
        await asyncio.sleep(poll_s)
    return bool(pred())


async def run_level(*, loss: float, n: int, seed: int, gap_s: float,
                    pool: ProcessPoolExecutor, state_dir: Path, radio: bool = False) -> Level:
    """``radio``: the GCS link is RADIO and the companion link clean (``loss`` unused)."""
    loop = asyncio.get_running_loop()
    started = loop.time()
    base = load_scenario("default")
    scenario = dataclasses.replace(base, fault=None)
    plan_settings = PlanSettings()
    gcs_imp = RADIO if radio else Impairment(drop_p=loss)
    agent_imp = Impairment() if radio else Impairment(drop_p=loss)
    level = Level(loss=gcs_imp.drop_p, n=n, deadline_s=plan_settings.deadline_s,
                  profile="radio" if radio else "loopback")
    gcs_port, agent_port = free_udp_port(), free_udp_port()
    pg = await ImpairmentProxy(target=("127.0.0.1", gcs_port), to_target=gcs_imp,
                               to_client=gcs_imp, seed=seed).start()
    pc = await ImpairmentProxy(target=("127.0.0.1", agent_port), to_target=agent_imp,
                               to_client=agent_imp, seed=seed + 1).start()
    sim_config = SimConfig(scenario=scenario, seed=seed, speedup=1.0, start_at_s=START_AT_S,
                           links=(f"udpout:127.0.0.1:{pg.port}", f"udpout:127.0.0.1:{pc.port}"))
    # GCS: the original mission is on the vehicle from the start (the simulator loads it).
    dispatcher = Dispatcher()
    gcs_link = MavLink(f"udpin:127.0.0.1:{gcs_port}", dispatcher=dispatcher,
                       source_system=GCS_SYSTEM_ID,
                       source_component=GCS_COMPONENT_ID)
    router = Router([gcs_link], dispatcher)
    store = MissionStore(state_dir)
    prepared = prepare(original_mission(scenario), scenario, Flavour.PX4)
    store.put(MissionRecord(system_id=1, flavour=Flavour.PX4, scenario=scenario.name,
                            crc32=rows_crc32(prepared.rows, Flavour.PX4),
                            waypoint_of_row=prepared.waypoint_of_row, reached_before=(),
                            kind="original", uploaded_unix_s=time.time()))
    daemon = GcsDaemon(router=router, scenario=scenario, plan_settings=plan_settings,
                       executor=pool, store=store,
                       settings=DaemonSettings(timeouts=MISSION_TIMEOUTS, vehicle_timeout_s=10.0))
    # Agent.
    acfg = AgentConfig.from_scenario(scenario)
    acfg = dataclasses.replace(
        acfg, link=dataclasses.replace(acfg.link, connect=f"udpin:127.0.0.1:{agent_port}"),
        # Only the bench's triggers: the battery-shortfall trigger is kept out of the way (its
        # own requests late in a long run would interleave with the bench's).
        policy=dataclasses.replace(acfg.policy, max_replans=100_000,
                                   min_replan_interval_s=1e9))
    link = MavlinkVehicleLink(acfg.link, series_cells=acfg.battery.series_cells,
                              mission_timeouts=MISSION_TIMEOUTS, command_timeouts=COMMANDS)
    events: list[AgentEvent] = []
    agent = OnboardAgent(link, acfg, params=scenario.vehicle.planner_params,
                         observer=events.append, ready_timeout_s=20.0)
    endpoints = await build(sim_config)
    vehicle = endpoints[0].vehicle
    allowed = {rows_crc32(prepared.rows, Flavour.PX4)}  # the original and every plan made, complete
    stop = asyncio.Event()
    tasks = [asyncio.create_task(serve(sim_config, stop=stop, endpoints=endpoints)),
             asyncio.create_task(daemon.run()), asyncio.create_task(agent.run())]

    async def monitor() -> None:
        last_rows: Any = None
        crc = 0
        while True:
            booked = daemon.book.get(1)
            if booked is not None and booked.state is ReplanState.UPLOADED:
                allowed.add(booked.crc32)
            planned = daemon.replanner.last.get(1)
            if planned is not None and planned.feasible:
                allowed.add(planned.crc32)
            if vehicle.rows is not last_rows:
                last_rows = vehicle.rows
                crc = rows_crc32(last_rows, Flavour.PX4)
            if vehicle.mode is FlightMode.MISSION:
                level.checks += 1
                if crc not in allowed:
                    level.violations += 1
                    if len(level.violation_samples) < 5:
                        level.violation_samples.append(
                            f"t={vehicle.time_s:.1f} MISSION with crc {crc:08x}, "
                            f"{len(last_rows)} rows, not a planned mission")
            await asyncio.sleep(0.01)

    tasks.append(asyncio.create_task(monitor()))
    try:
        if not await _wait(lambda: agent.view().health is not None
                           and agent.view().sample is not None
                           and agent.mission is not None, 60.0):
            raise RuntimeError(f"loss {loss}: the agent never had an estimate: {events[-5:]}")
        for k in range(n):
            level.trials.append(await _trial(k, agent, link, daemon, vehicle, events,
                                             deadline_s=plan_settings.deadline_s, gap_s=gap_s))
            t = level.trials[-1]
            print(f"  {level.profile} loss {loss:.0%} trial {k}: {'ok' if t.ok else 'FAIL'} "
                  f"{t.latency_s:.2f} s {t.outcome} wait {t.agent_wait_s:.1f} s "
                  f"bound {t.gcs_bound_s:.1f} s {t.phases_s}", flush=True)
            if vehicle.ended:
                print(f"  loss {loss:.0%}: the flight ended after {k + 1} trials", flush=True)
                break
    finally:
        level.proxy = {"gcs_link": dataclasses.asdict(pg.counters()),
                       "companion_link": dataclasses.asdict(pc.counters())}
        stop.set()
        for t in tasks[1:]:
            t.cancel()
        await asyncio.wait(tasks, timeout=10.0)
        router.close()
        await pg.close()
        await pc.close()
        level.wall_s = loop.time() - started
    return level


async def _trial(k: int, agent: OnboardAgent, link: MavlinkVehicleLink, daemon: GcsDaemon,
                 vehicle: Any, events: list[AgentEvent], *, deadline_s: float,
                 gap_s: float) -> Trial:
    loop = asyncio.get_running_loop()
    trial = Trial(index=k)
    await asyncio.sleep(gap_s)
    if agent.policy.phase is not Phase.FLYING or vehicle.mode is not FlightMode.MISSION:
        trial.phases_s["recovered_first"] = 1.0
        await _recover(agent, link, vehicle, daemon, gap_s=gap_s)
    view = agent.view()
    health, sample = view.health, view.sample  # the bench's trigger point (see docstring)
    assert health is not None and sample is not None
    state = link.state()
    trigger = dataclasses.replace(
        health, time_s=state.time_s, position_enu_m=sample.position_enu_m,
        next_seq=max(state.mission_seq, 0),
        faults=(FaultReport(type=FaultType.PARASITIC_LOAD, magnitude=2.0, key=f"bench-{k}"),))
    mark = len(events)
    t0 = loop.time()
    agent.offer(trigger)
    limit = deadline_s + 10.0

    def resumed() -> AgentEvent | None:
        seen_verified = False
        for e in events[mark:]:
            if e.kind == "verified":
                seen_verified = True
            elif seen_verified and e.kind == "mode_set" and e.detail == "MISSION":
                return e
        return None

    def gave_up() -> AgentEvent | None:
        return next((e for e in events[mark:] if e.kind == "decision"
                     and e.action is not None and e.action.value in ("rtl", "land")), None)

    gcs_rtt_s = math.nan

    def watch() -> bool:
        """Done yet? Meanwhile: the agent's wait for a plan while it waits, and the GCS's round
        trip until it has planned (what its uploader's bound is computed from)."""
        nonlocal gcs_rtt_s
        if agent.policy.phase is Phase.WAITING:
            trial.agent_wait_s = agent.policy_config().plan_timeout_s
            trial.agent_rtt_s = link.state().gcs_round_trip_s
        planned = daemon.replanner.last.get(1)
        if planned is None or planned.request_id != trial.request_id or trial.request_id == 0:
            gcs_rtt_s = daemon.rtts.get(1).round_trip_s
        if trial.request_id == 0:
            decision = next((e for e in events[mark:] if e.kind == "decision"), None)
            trial.request_id = decision.request_id if decision is not None else 0
        return resumed() is not None or gave_up() is not None

    # Long enough for the slowest outcome the agent allows itself: its wait, then RTL.
    wait_limit_s = max(limit, agent.policy_config().plan_timeout_s) + 20.0
    while not watch() and loop.time() - t0 < wait_limit_s:
        if math.isfinite(trial.agent_wait_s):
            wait_limit_s = max(wait_limit_s, trial.agent_wait_s + 20.0)
        await asyncio.sleep(0.02)
    decision = next((e for e in events[mark:] if e.kind == "decision"), None)
    trial.request_id = decision.request_id if decision is not None else 0
    planned = daemon.replanner.last.get(1)
    if planned is not None and planned.request_id == trial.request_id:
        trial.gcs_rtt_s = gcs_rtt_s
        trial.gcs_bound_s = deadline_s + transfer_budget_s(len(planned.rows), gcs_rtt_s,
                                                           floor_s=TRANSFER_FLOOR_S)
    done, failed = resumed(), gave_up()
    for e in events[mark:]:
        name = {"request_sent": "request_sent", "verified": "verified"}.get(e.kind)
        if e.kind == "status":
            name = "status_" + e.detail.split()[0].split("=")[1]
        elif e.kind == "mode_set":
            name = f"mode_{e.detail}"
        if name is not None and name not in trial.phases_s:
            trial.phases_s[name] = round(e.wall_s - t0, 3)
    booked = daemon.book.get(1)
    if booked is not None and booked.request_id == trial.request_id:
        trial.gcs_status = (f"{booked.state.name.lower()} {booked.reason.name.lower()} "
                            f"{booked.detail}").strip()
        trial.phases_s["gcs_received"] = round(booked.received_at_s - t0, 3)
        planned = daemon.replanner.last.get(1)
        if planned is not None:
            trial.phases_s["gcs_plan_s"] = round(planned.build_s + planned.search_s, 3)
    if done is not None:
        trial.latency_s = done.wall_s - t0
        want = booked.crc32 if booked is not None and booked.request_id == trial.request_id \
            else None
        await asyncio.sleep(0.05)
        trial.truth_crc_ok = (want is not None and vehicle.mode is FlightMode.MISSION
                              and rows_crc32(vehicle.rows, Flavour.PX4) == want)
        trial.ok = trial.truth_crc_ok
        trial.outcome = "resumed" if trial.ok else "truth mismatch"
    elif failed is not None:
        trial.latency_s = failed.wall_s - t0
        trial.outcome = f"{failed.action.value if failed.action else '?'}: {failed.detail}"
        if "NO_PLAN" in failed.detail and trial.gcs_status:
            trial.outcome += f" ({trial.gcs_status.split(':')[0]})"
    else:
        trial.outcome = "no outcome in time"
        trial.latency_s = loop.time() - t0
    if not trial.ok:
        trial.events = [f"{e.wall_s - t0:.3f} {e.kind} {e.action.value if e.action else ''} "
                        f"{e.detail}".strip() for e in events[mark:]][:60]
    return trial


async def _recover(agent: OnboardAgent, link: MavlinkVehicleLink, vehicle: Any,
                   daemon: GcsDaemon, *, gap_s: float) -> None:
    """After a failed trial (RTL): once the GCS is done with the old request and its statuses
    have stopped, back to flying whatever complete mission the vehicle holds. Bench only (the
    agent never resumes after a fallback); the truth monitor still checks what is flown."""
    await _wait(lambda: agent.policy.phase not in (Phase.WAITING, Phase.FETCHING), 5.0)
    await _wait(lambda: not daemon.book.active(), 60.0)
    await asyncio.sleep(gap_s)
    agent.policy = dataclasses.replace(agent.policy, phase=Phase.FLYING,
                                       waiting_since_s=math.nan)
    with contextlib.suppress(Exception):
        await link.set_mode(agent_mode_mission())
    await _wait(lambda: vehicle.mode is FlightMode.MISSION, 5.0)


def agent_mode_mission() -> Any:
    from onboard.link.modes import Mode

    return Mode.MISSION


def _table(levels: list[Level]) -> str:
    lines = [("| link | loss each way | replans | resumed | of which within deadline + 10 s | "
              "p50 s | p95 s | max s | agent RTT s | agent wait s | GCS bound s | "
              "mission-mode checks | violations | outcomes |"),
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for lv in levels:
        s = lv.summary()
        fmt = (lambda v: "-" if v is None else f"{v:.2f}")
        span = (lambda r: "-" if r is None else f"{r[0]:.2f}" if r[0] == r[1]
                else f"{r[0]:.2f}..{r[1]:.2f}")
        link = ("radio GCS link (300 ms, 57,600 bit/s), wired companion" if lv.profile == "radio"
                else "loopback, both links")
        lines.append(f"| {link} | {lv.loss:.0%} | {s['n']} | {s['ok']} | {s['within_10_s']} | "
                     f"{fmt(s['p50_s'])} | {fmt(s['p95_s'])} | {fmt(s['max_s'])} | "
                     f"{span(s['agent_rtt_s'])} | {span(s['agent_wait_s'])} | "
                     f"{span(s['gcs_bound_s'])} | {s['checks']} | {s['violations']} | "
                     f"{', '.join(f'{k}: {v}' for k, v in s['outcomes'].items())} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=50)
    ap.add_argument("--levels", default="0,10,20,30,40,50", help="loss percent per link")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--radio", action="store_true",
                    help="also the telemetry radio on the GCS link: 300 ms one way, 10%% loss, "
                         "57,600 bit/s")
    ap.add_argument("--radio-n", type=int, default=None, help="radio replans (default --n)")
    ap.add_argument("--gap-s", type=float, default=3.5)
    ap.add_argument("--out", type=Path, default=Path("out"))
    ap.add_argument("--tag", default="", help="suffix of the JSON file name")
    args = ap.parse_args(argv)
    try:
        levels = [float(x) / 100.0 for x in args.levels.split(",") if x]
    except ValueError:
        print(f"bench_lossy_replan: --levels {args.levels!r}: expected percents like 0,30",
              file=sys.stderr)
        return ExitCode.BAD_INPUT
    radio_n = args.n if args.radio_n is None else args.radio_n
    if args.n < 1 or radio_n < 1 or not all(0.0 <= x < 1.0 for x in levels) or args.gap_s < 0:
        print(f"bench_lossy_replan: bad arguments: n {args.n}, levels {args.levels!r}, "
              f"gap {args.gap_s}", file=sys.stderr)
        return ExitCode.BAD_INPUT
    quiet = logging.StreamHandler()
    quiet.setLevel(logging.CRITICAL)
    logging.getLogger().addHandler(quiet)
    pool = ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn"))
    for f in [pool.submit(warm_up) for _ in range(2)]:
        f.result(timeout=120)
    results: list[Level] = []
    runs = [(loss, args.n, False) for loss in levels] + ([(RADIO.drop_p, radio_n, True)]
                                                        if args.radio else [])
    try:
        for loss, n, radio in runs:
            with tempfile.TemporaryDirectory() as tmp:
                lv = asyncio.run(run_level(loss=loss, n=n, seed=args.seed, gap_s=args.gap_s,
                                           pool=pool, state_dir=Path(tmp), radio=radio))
            results.append(lv)
            print(_table([lv]).splitlines()[-1], flush=True)
    finally:
        pool.shutdown(cancel_futures=True)
    print()
    print(_table(results))
    args.out.mkdir(parents=True, exist_ok=True)
    out = args.out / f"bench_lossy_replan{args.tag}.json"
    out.write_text(json.dumps({
        "seed": args.seed, "gap_s": args.gap_s, "radio": dataclasses.asdict(RADIO),
        "timeouts": dataclasses.asdict(MISSION_TIMEOUTS),
        "plan_timeout_s": PolicyConfig().plan_timeout_s,
        "commands": dataclasses.asdict(COMMANDS), "python": platform.python_version(),
        "levels": [lv.summary() | {"trials": [dataclasses.asdict(t) for t in lv.trials],
                                   "violation_samples": lv.violation_samples,
                                   "proxy": lv.proxy} for lv in results]}, indent=1))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
