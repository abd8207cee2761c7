"""Twenty vehicles: one simulator process serving N sysids, N onboard agents in
one process (this one), one `gcs serve`; every vehicle hits the same scripted fault, so all N
ask for a replan within a few seconds, and the daemon's deadline counts from receipt.

    PYTHONPATH=. .venv/bin/python bench/bench_fleet.py [--vehicles 20] [--stagger 0.25]
        [--start-at 195] [--out out/bench_fleet]

The simulator fast-forwards vehicle N to ``start_at - (N-1)*stagger`` s of the `default`
scenario's flight (`mavlink-sim run --vehicles N --start-at S --stagger D`), so the cell loss at
207 s reaches the vehicles ``stagger`` s apart in wall time (speed-up 1; the clock is real time
anyway while they hold). The daemon is told which mission each vehicle flies through its state
file, as bench_latency does.

Per vehicle: receipt -> UPLOADED (the daemon's own latency_s), request -> resume (the agent's
events, this process's clock), whether the deadline from receipt was met, the planner's search
budget and the time the job waited for a worker, the CRC32 planned for that sysid, the one the
agent verified and the one it flies at the end, and the plan's reward against the same request
served alone: after the fleet run each captured REPLAN_REQUEST (through the wire encoding) is
planned again by the daemon's own job code, one at a time in a fresh single worker, with the
full deadline and the same seed.
"""

from __future__ import annotations

import argparse
import asyncio
import dataclasses
import json
import logging
import math
import multiprocessing
import os
import re
import socket
import statistics
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs.config import load_config  # noqa: E402
from gcs.cli.serve_commands import plan_settings  # noqa: E402
from gcs.demo.processes import DemoError, bin_path, processes, wait_for_line  # noqa: E402
from gcs.link.messages import ReceivedRequest, received_request  # noqa: E402
from gcs.services.original import prepare  # noqa: E402
from missions.plan_items import original_mission  # noqa: E402
from gcs.services.planjob import run_job, warm_up  # noqa: E402
from gcs.services.situation import make_job  # noqa: E402
from gcs.services.store import MissionRecord, MissionStore  # noqa: E402
from missions.items import Flavour, rows_crc32  # noqa: E402
from missions.loader import load_scenario  # noqa: E402
from missions.mavlink import uav_replan_dialect as dialect  # noqa: E402
from missions.mavlink.identity import (  # noqa: E402
    AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID,
)
from missions.mavlink.replan import ReplanRequest  # noqa: E402
from missions.mavlink.replan_codec import request_msg  # noqa: E402
from onboard.agent import AgentEvent, OnboardAgent  # noqa: E402
from onboard.config import AgentConfig  # noqa: E402
from onboard.link.vehicle import MavlinkVehicleLink  # noqa: E402
from onboard.policy import ActionKind  # noqa: E402
from missions.exit_codes import ExitCode  # noqa: E402

log = logging.getLogger("bench_fleet")
_ENDED = (ActionKind.RESUME, ActionKind.RTL, ActionKind.LAND)


@dataclass(frozen=True, slots=True, kw_only=True)
class FleetSpec:
    vehicles: int = 20
    scenario: str = "default"
    start_at_s: float = 195.0  # the default scenario's cell loss is at 207 s
    stagger_s: float = 0.25
    speedup: float = 1.0
    deadline_s: float | None = None  # None: the scenario's (1.5 s)
    workers: int = 2
    seed: int = 0
    wall_limit_s: float = 120.0  # for the agents, from their start
    solo: bool = True

    def __post_init__(self) -> None:
        if not 1 <= self.vehicles <= 50:
            raise ValueError(f"vehicles must be 1..50, got {self.vehicles!r}")
        if self.start_at_s - (self.vehicles - 1) * self.stagger_s < 0:
            raise ValueError("start_at - (vehicles-1)*stagger must be >= 0")


@dataclass(slots=True)
class AgentSide:
    """What one in-process agent did (its observer's events) and asked (its requests)."""

    system_id: int
    events: list[AgentEvent] = field(default_factory=list)
    requests: list[ReplanRequest] = field(default_factory=list)
    final_crc32: int = 0

    def first(self, kind: str, action: ActionKind | None = None) -> AgentEvent | None:
        return next((e for e in self.events if e.kind == kind
                     and (action is None or e.action is action)), None)

    def ended(self) -> AgentEvent | None:
        return next((e for e in self.events if e.kind == "decision" and e.action in _ENDED),
                    None)


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleResult:
    system_id: int
    request_id: int
    outcome: str  # resume | rtl | land | none
    request_to_resume_s: float
    receipt_to_uploaded_s: float  # the daemon's latency_s (receipt -> REPLAN_STATUS uploaded)
    deadline_met: bool
    waited_s: float  # receipt -> a worker took the job
    search_budget_s: float
    search_s: float
    build_s: float
    planned_crc32: int  # from the worker, for this sysid
    uploaded_crc32: int  # the daemon's mission_uploaded for this sysid
    verified_crc32: int  # what the agent downloaded from its vehicle and checked
    final_crc32: int  # the mission the agent holds at the end
    reward: float
    solo_reward: float
    solo_search_s: float

    @property
    def reward_ratio(self) -> float:
        return self.reward / self.solo_reward if self.solo_reward > 0 else math.nan

    def as_json(self) -> dict[str, object]:
        out = dataclasses.asdict(self)
        out["reward_ratio"] = self.reward_ratio
        for key in ("planned_crc32", "uploaded_crc32", "verified_crc32", "final_crc32"):
            out[key] = f"{out[key]:08x}"
        return out


@dataclass(frozen=True, slots=True, kw_only=True)
class FleetRun:
    spec: FleetSpec
    deadline_s: float
    vehicles: tuple[VehicleResult, ...]
    request_window_s: float  # first to last REPLAN_REQUEST sent
    queued_jobs: int  # replan_queued events in the daemon log
    load_1min: float  # os.getloadavg() at the end of the fleet run
    cpu_s: dict[str, float]  # CPU seconds while the agents ran: sim, gcs (+ workers), agents
    agents_wall_s: float
    log_dir: Path

    def summary(self) -> dict[str, object]:
        def stats(values: Sequence[float]) -> dict[str, float]:
            v = sorted(x for x in values if math.isfinite(x))
            if not v:
                return {"p50": math.nan, "p95": math.nan, "max": math.nan}
            return {"p50": statistics.median(v), "p95": _quantile(v, 0.95), "max": v[-1]}
        vs = self.vehicles
        return {
            "vehicles": len(vs), "resumed": sum(v.outcome == "resume" for v in vs),
            "deadline_s": self.deadline_s, "deadline_met": sum(v.deadline_met for v in vs),
            "request_window_s": self.request_window_s, "queued_jobs": self.queued_jobs,
            "receipt_to_uploaded_s": stats([v.receipt_to_uploaded_s for v in vs]),
            "request_to_resume_s": stats([v.request_to_resume_s for v in vs]),
            "waited_s": stats([v.waited_s for v in vs]),
            "search_budget_s": stats([v.search_budget_s for v in vs]),
            "reward_ratio": stats([v.reward_ratio for v in vs]),
            "reward_below_solo": sum(v.reward < v.solo_reward for v in vs),
            "reward_above_solo": sum(v.reward > v.solo_reward for v in vs),
            "load_1min": self.load_1min, "cpu_s": self.cpu_s,
            "agents_wall_s": self.agents_wall_s,
        }


def _quantile(sorted_values: Sequence[float], q: float) -> float:
    """Linear-interpolation quantile of an already sorted list."""
    if len(sorted_values) == 1:
        return sorted_values[0]
    pos = q * (len(sorted_values) - 1)
    lo = math.floor(pos)
    hi = min(lo + 1, len(sorted_values) - 1)
    return sorted_values[lo] + (pos - lo) * (sorted_values[hi] - sorted_values[lo])


def free_port_block(n: int) -> int:
    """A base port b with b+1..b+n all free on 127.0.0.1 (the simulator's companion ports)."""
    for base in range(23000 + (os.getpid() % 97) * 300, 60000, 97):
        socks = []
        try:
            for k in range(1, n + 1):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                socks.append(s)
                s.bind(("127.0.0.1", base + k))
        except OSError:
            continue
        finally:
            for s in socks:
                s.close()
        return base
    raise DemoError(f"no block of {n} free UDP ports")


def cpu_s(pid: int, *, descendants: bool = True) -> float:
    """CPU seconds (user + system) of a process and its live descendants, from /proc."""
    tick = os.sysconf("SC_CLK_TCK")
    total, todo = 0.0, [pid]
    while todo:
        p = todo.pop()
        try:
            fields = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / tick
            for task in Path(f"/proc/{p}/task").iterdir() if descendants else ():
                todo += [int(c) for c in (task / "children").read_text().split()]
        except (OSError, IndexError, ValueError):
            continue
    return total


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def original_records(scenario_name: str, n: int, state_dir: Path) -> MissionRecord:
    """The mission every vehicle flies (the scenario's original), recorded for sysids 1..n."""
    scenario = load_scenario(scenario_name)
    prepared = prepare(original_mission(scenario), scenario, Flavour.PX4)
    store = MissionStore(state_dir)
    record = MissionRecord(system_id=1, flavour=Flavour.PX4, scenario=scenario.name,
                           crc32=rows_crc32(prepared.rows, Flavour.PX4),
                           waypoint_of_row=prepared.waypoint_of_row, reached_before=(),
                           kind="original", uploaded_unix_s=time.time())
    for k in range(1, n + 1):
        store.put(dataclasses.replace(record, system_id=k))
    return record


# --- the agents, all in this process --------------------------------------------------------
async def run_agents(spec: FleetSpec, *, companion_base: int, plan_timeout_s: float | None = None
                     ) -> list[AgentSide]:
    """N OnboardAgents in one event loop, agent k on udpin:127.0.0.1:(base+k) as sysid k, until
    every one has resumed (or fallen back) or the wall limit."""
    scenario = load_scenario(spec.scenario)
    base = AgentConfig.from_scenario(scenario)
    policy = base.policy if plan_timeout_s is None else dataclasses.replace(
        base.policy, plan_timeout_s=plan_timeout_s)
    sides: list[AgentSide] = []
    agents: list[OnboardAgent] = []
    for k in range(1, spec.vehicles + 1):
        config = dataclasses.replace(base, policy=policy, link=dataclasses.replace(
            base.link, connect=f"udpin:127.0.0.1:{companion_base + k}", system_id=k))
        link = MavlinkVehicleLink(config.link, series_cells=config.battery.series_cells)
        side = AgentSide(system_id=k)
        _capture_requests(link, side)
        agents.append(OnboardAgent(link, config, params=scenario.vehicle.planner_params,
                                   observer=side.events.append, ready_timeout_s=30.0))
        sides.append(side)
    loop = asyncio.get_running_loop()
    async with asyncio.TaskGroup() as tg:
        tasks = [tg.create_task(a.run(), name=f"agent {k + 1}") for k, a in enumerate(agents)]
        limit = loop.time() + spec.wall_limit_s
        while loop.time() < limit and not all(s.ended() for s in sides):
            await asyncio.sleep(0.05)
        await asyncio.sleep(0.5)  # the last resumes' mode commands
        for side, agent in zip(sides, agents):
            side.final_crc32 = agent.mission.crc32 if agent.mission is not None else 0
        for task in tasks:
            task.cancel()
    return sides


def _capture_requests(link: MavlinkVehicleLink, side: AgentSide) -> None:
    """Record each request as it leaves."""
    send = link.request_replan

    def request_replan(request: ReplanRequest) -> None:
        side.requests.append(request)
        send(request)

    link.request_replan = request_replan  # type: ignore[method-assign]


def as_received(system_id: int, request: ReplanRequest) -> ReceivedRequest:
    """The request as the daemon decoded it: through the wire encoding (float32, 1e-7 deg)."""
    mav = dialect.MAVLink(None, srcSystem=system_id, srcComponent=AGENT_COMPONENT_ID)
    wire = request_msg(request, target_system=GCS_SYSTEM_ID,
                       target_component=GCS_COMPONENT_ID).pack(mav)
    return received_request(mav.decode(bytearray(wire)))


# --- the daemon's log ------------------------------------------------------------------------
_KV = re.compile(r"\b([a-z_0-9]+)=(\S+)")


def daemon_events(text: str, event: str) -> list[dict[str, str]]:
    return [dict(_KV.findall(line)) for line in text.splitlines() if f"event={event} " in line]


def _by_vehicle(rows: list[dict[str, str]], **match: str) -> dict[int, dict[str, str]]:
    out: dict[int, dict[str, str]] = {}
    for row in rows:
        if all(row.get(k) == v for k, v in match.items()) and "sysid" in row:
            out.setdefault(int(row["sysid"]), row)
    return out


def _num(row: dict[str, str] | None, key: str) -> float:
    try:
        return float(row[key]) if row is not None else math.nan
    except (KeyError, ValueError):
        return math.nan


def _hex(row: dict[str, str] | None, key: str) -> int:
    try:
        return int(row[key], 16) if row is not None else 0
    except (KeyError, ValueError):
        return 0


# --- solo: the same requests, one at a time -------------------------------------------------
def solo_rewards(spec: FleetSpec, record: MissionRecord, requests: dict[int, ReceivedRequest],
                 deadline_s: float) -> dict[int, tuple[float, float]]:
    """(reward, search_s) per sysid with the request planned alone (full deadline, same seed)."""
    scenario = load_scenario(spec.scenario)
    config = load_config(None, {}).replace(deadline_s=deadline_s, seed=spec.seed)
    settings = plan_settings(config, scenario)
    out: dict[int, tuple[float, float]] = {}
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        pool.submit(warm_up).result()
        for sysid, req in sorted(requests.items()):
            job = make_job(req, scenario=scenario,
                           record=dataclasses.replace(record, system_id=sysid),
                           settings=settings, flavour=Flavour.PX4,
                           deadline_at_s=time.monotonic() + deadline_s)
            result = pool.submit(run_job, job).result()
            out[sysid] = (result.reward if result.feasible else 0.0, result.search_s)
    return out


# --- one fleet run ----------------------------------------------------------------------------
def run_fleet(spec: FleetSpec, out: Path) -> FleetRun:
    scenario = load_scenario(spec.scenario)
    deadline_s = spec.deadline_s if spec.deadline_s is not None else scenario.replanning.deadline_s
    logs = out / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    state = out / "gcs"
    record = original_records(spec.scenario, spec.vehicles, state)
    gcs_port = _free_port()
    companion_base = free_port_block(spec.vehicles)
    with processes(logs) as group:
        serve = group.start("serve", [
            bin_path("gcs"), "serve", "--connect", f"udpin:127.0.0.1:{gcs_port}", "--plain",
            "--scenario", spec.scenario, "--state-dir", str(state), "--deadline",
            str(deadline_s), "--workers", str(spec.workers), "--seed", str(spec.seed)])
        wait_for_line(serve, r"event=serving", 60.0)
        sim = group.start("sim", [
            bin_path("mavlink-sim"), "run", "--scenario", spec.scenario, "--vehicles",
            str(spec.vehicles), "--start-at", str(spec.start_at_s), "--stagger",
            str(spec.stagger_s), "--speedup", str(spec.speedup), "--gcs-port", str(gcs_port),
            "--companion-port", str(companion_base), "--seed", str(spec.seed)])
        wait_for_line(sim, rf"vehicle {spec.vehicles} \S+ ready", 120.0)
        before = {"sim": cpu_s(sim.popen.pid), "gcs": cpu_s(serve.popen.pid),
                  "agents": cpu_s(os.getpid(), descendants=False)}
        t0 = time.monotonic()
        sides = asyncio.run(run_agents(spec, companion_base=companion_base))
        wall = time.monotonic() - t0
        load = os.getloadavg()[0]
        used = {"sim": cpu_s(sim.popen.pid), "gcs": cpu_s(serve.popen.pid),
                "agents": cpu_s(os.getpid(), descendants=False)}
        used = {k: used[k] - before[k] for k in used}
    text = serve.log_path.read_text(errors="replace")
    statuses = daemon_events(text, "replan_status")
    uploaded = _by_vehicle(statuses, state="uploaded")
    planned = _by_vehicle(daemon_events(text, "replan_planned"))
    missions = _by_vehicle(daemon_events(text, "mission_uploaded"))
    requests = {s.system_id: as_received(s.system_id, s.requests[0]) for s in sides
                if s.requests}
    solo = solo_rewards(spec, record, requests, deadline_s) if spec.solo else {}
    results = []
    for side in sides:
        k = side.system_id
        sent, ended = side.first("request_sent"), side.ended()
        verified = side.first("verified")
        outcome = ended.action.value if ended is not None and ended.action else "none"
        latency = _num(uploaded.get(k), "latency_s")
        reward = _num(uploaded.get(k), "reward")
        results.append(VehicleResult(
            system_id=k, request_id=sent.request_id if sent else -1, outcome=outcome,
            request_to_resume_s=(ended.wall_s - sent.wall_s
                                 if sent and ended and ended.action is ActionKind.RESUME
                                 else math.nan),
            receipt_to_uploaded_s=latency, deadline_met=latency <= deadline_s,
            waited_s=_num(planned.get(k), "waited_s"),
            search_budget_s=_num(planned.get(k), "budget_s"),
            search_s=_num(planned.get(k), "search_s"), build_s=_num(planned.get(k), "build_s"),
            planned_crc32=_hex(planned.get(k), "crc32"),
            uploaded_crc32=_hex(missions.get(k), "crc32"),
            verified_crc32=int(m.group(1), 16) if verified and (
                m := re.search(r"crc32=([0-9a-f]{8})", verified.detail)) else 0,
            final_crc32=side.final_crc32, reward=reward if math.isfinite(reward) else 0.0,
            solo_reward=solo.get(k, (math.nan, math.nan))[0],
            solo_search_s=solo.get(k, (math.nan, math.nan))[1]))
    sent_at = [e.wall_s for s in sides if (e := s.first("request_sent")) is not None]
    return FleetRun(
        spec=spec, deadline_s=deadline_s, vehicles=tuple(results),
        request_window_s=max(sent_at) - min(sent_at) if sent_at else math.nan,
        queued_jobs=len(daemon_events(text, "replan_queued")), load_1min=load, cpu_s=used,
        agents_wall_s=wall, log_dir=logs)


# --- report -----------------------------------------------------------------------------------
def table(run: FleetRun) -> str:
    head = (f"{'sysid':>5} {'outcome':>7} {'rx->upl s':>9} {'met':>3} {'req->res s':>10} "
            f"{'wait s':>6} {'budget s':>8} {'search s':>8} {'reward':>6} {'solo':>5} "
            f"{'ratio':>5} {'crc32':>8} {'same':>4}")
    lines = [head, "-" * len(head)]
    for v in run.vehicles:
        same = v.planned_crc32 == v.uploaded_crc32 == v.verified_crc32 == v.final_crc32 != 0
        lines.append(
            f"{v.system_id:>5} {v.outcome:>7} {v.receipt_to_uploaded_s:>9.3f} "
            f"{'yes' if v.deadline_met else 'NO':>3} {v.request_to_resume_s:>10.3f} "
            f"{v.waited_s:>6.3f} {v.search_budget_s:>8.3f} {v.search_s:>8.3f} "
            f"{v.reward:>6.0f} {v.solo_reward:>5.0f} {v.reward_ratio:>5.2f} "
            f"{v.planned_crc32:08x} {'yes' if same else 'NO':>4}")
    s = run.summary()
    lat, res = s["receipt_to_uploaded_s"], s["request_to_resume_s"]
    ratio = s["reward_ratio"]
    assert isinstance(lat, dict) and isinstance(res, dict) and isinstance(ratio, dict)
    lines += [
        "",
        f"{s['vehicles']} vehicles, {s['resumed']} resumed; requests sent within "
        f"{s['request_window_s']:.2f} s; {s['queued_jobs']} jobs found every worker busy",
        f"receipt -> uploaded: p50 {lat['p50']:.3f} s, p95 {lat['p95']:.3f} s, max "
        f"{lat['max']:.3f} s; deadline {s['deadline_s']} s met by {s['deadline_met']}",
        f"request -> resume:   p50 {res['p50']:.3f} s, p95 {res['p95']:.3f} s, max "
        f"{res['max']:.3f} s",
        f"reward / solo: p50 {ratio['p50']:.3f}, min over vehicles "
        f"{min((v.reward_ratio for v in run.vehicles), default=math.nan):.3f}; "
        f"{s['reward_below_solo']} below solo, {s['reward_above_solo']} above",
        f"load average (1 min) at the end: {s['load_1min']:.2f} on {os.cpu_count()} cores; "
        f"CPU s over the {run.agents_wall_s:.0f} s the agents ran: "
        + ", ".join(f"{k} {v:.1f}" for k, v in run.cpu_s.items()),
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", type=int, default=20)
    ap.add_argument("--scenario", default="default")
    ap.add_argument("--start-at", type=float, default=195.0, help="flight s; fault at 207 s")
    ap.add_argument("--stagger", type=float, default=0.25,
                    help="s between the vehicles' starting points (0: the same instant)")
    ap.add_argument("--deadline", type=float, default=None, help="s; default the scenario's")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-solo", action="store_true", help="skip the solo re-plans")
    ap.add_argument("--out", type=Path, default=Path("out/bench_fleet"))
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, handlers=[
        logging.FileHandler(_agents_log(args.out), mode="w")],
        format="%(asctime)s %(levelname)s %(name)s %(message)s")
    spec = FleetSpec(vehicles=args.vehicles, scenario=args.scenario, start_at_s=args.start_at,
                     stagger_s=args.stagger, deadline_s=args.deadline, workers=args.workers,
                     seed=args.seed, solo=not args.no_solo)
    load_before = os.getloadavg()[0]
    t0 = time.monotonic()
    try:
        run = run_fleet(spec, args.out)
    except DemoError as exc:
        print(f"bench_fleet: {exc}", file=sys.stderr)
        return ExitCode.INVALID
    print(table(run))
    print(f"load average (1 min) before: {load_before:.2f}; wall {time.monotonic() - t0:.0f} s")
    (args.out / "bench_fleet.json").write_text(json.dumps({
        "spec": dataclasses.asdict(spec), "summary": run.summary(), "load_1min_before":
        load_before, "vehicles": [v.as_json() for v in run.vehicles]}, indent=1))
    print(f"written {args.out / 'bench_fleet.json'}; logs in {run.log_dir}")
    return 0


def _agents_log(out: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    return out / "agents.log"


if __name__ == "__main__":
    sys.exit(main())
