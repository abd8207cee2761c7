"""Mission uploads with readback through the impairment proxy, at the shipped settings.

Run: .venv/bin/python bench/bench_lossy.py [--n 50] [--levels 0,10,20,30,40,50] [--radio]
     [--lanes 5] [--signed] [--duplicate P] [--reorder P] [--corrupt P] [--delay-ms D]
     [--jitter-ms J] [--out out/]

This bench measures the upload and its readback only; ``--whole`` runs
bench/bench_lossy_replan.py instead (the whole replan path: request, plan, upload, status, the
agent's verify, resume).

The GCS side is the shipped mission-protocol client (``ProtocolTimeouts()``: the retransmission
timeout measured from each exchange, RFC 6298, doubled on loss) driven as gcs/link/transfers.py
drives it: upload, read back, compare, and again until verified or the replan's service bound
runs out (the 1.5 s planning deadline plus ``transfer_budget_s`` at the round trip measured so
far, gcs/services/uploader.py). Each lane keeps its link's estimate from one upload to the next,
as the daemon's RttBook does. The vehicle is MissionServer with PX4's mission-protocol timers
(0.25 s re-request, 5 s protocol timeout) behind a pymavlink ``udpin`` socket on 127.0.0.1. The
same loss applies in each direction; ``--radio`` adds the telemetry-radio profile (300 ms one
way, 10% loss, 57,600 bit/s each way). ``--lanes`` vehicles run their trials side by side.

Consecutive trials alternate between two 40-item missions, so a partial or mixed mission would
show: after every attempt, and on every commit, the vehicle's rows must be exactly the previous
mission or exactly the new one. Prints a table, writes out/bench_lossy.json.

The endpoint pieces (UdpLink, VehicleEndpoint, run_machine, upload_with_retries) are reused by
tests/missions/mavlink/test_signing.py and tests/mavlink_sim/impair/test_proxy.py.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")

import argparse  # noqa: E402
import asyncio  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from dataclasses import asdict, dataclass, field  # noqa: E402
from pathlib import Path  # noqa: E402
from types import TracebackType  # noqa: E402
from typing import Any  # noqa: E402

from pymavlink import mavutil  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs.services.uploader import TRANSFER_FLOOR_S  # noqa: E402
from mavlink_sim.impair.proxy import Impairment, ImpairmentProxy  # noqa: E402
from missions.commands import MavCmd, MavFrame  # noqa: E402
from missions.items import ItemRow, mission_to_rows  # noqa: E402
from missions.mavlink.dialect import mavlink_for  # noqa: E402
from missions.mavlink.driver import drive  # noqa: E402
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID  # noqa: E402
from missions.mavlink.mission_client import DownloadClient, UploadClient  # noqa: E402
from missions.mavlink.mission_server import (  # noqa: E402
    MissionReplaced,
    MissionServer,
    ServerConfig,
    VehicleTimeouts,
)
from missions.mavlink.rtt import RttEstimate, transfer_budget_s  # noqa: E402
from missions.mavlink.signing import (  # noqa: E402
    LinkPolicy,
    SigningKey,
    apply_signing,
    signing_counters,
)
from missions.mavlink.transfer import (  # noqa: E402
    Failed,
    ProtocolTimeouts,
    Succeeded,
    TransferResult,
)
from missions.mission import Mission, MissionItem, waypoint  # noqa: E402

GCS = (GCS_SYSTEM_ID, GCS_COMPONENT_ID)
VEHICLE = (1, 1)
SHIPPED = ProtocolTimeouts()  # what gcs serve and gcs upload run with
PLANNING_DEADLINE_S = 1.5  # the shipped scenarios' replan deadline
RADIO = Impairment(drop_p=0.10, delay_ms=300.0, rate_bps=57_600.0)  # telemetry radio, each way


class UdpLink:
    """A pymavlink UDP connection on our dialect (optionally signed), read by the event loop."""

    def __init__(self, url: str, *, source_system: int, source_component: int,
                 key: SigningKey | None = None, policy: LinkPolicy | None = None,
                 link_id: int = 1) -> None:
        self.conn: Any = mavutil.mavlink_connection(url, source_system=source_system,
                                                    source_component=source_component)
        self.mav = mavlink_for(self.conn, source_system=source_system,
                               source_component=source_component)
        if key is not None:
            apply_signing(self.conn, key, policy=policy or LinkPolicy.require_signed(),
                          link_id=link_id)
        self.handler: Callable[[Any], None] | None = None
        self.received = 0
        self.bad_data = 0
        self._loop: asyncio.AbstractEventLoop | None = None

    @property
    def port(self) -> int:
        return int(self.conn.port.getsockname()[1])

    def start(self) -> UdpLink:
        self._loop = asyncio.get_running_loop()
        self._loop.add_reader(self.conn.port.fileno(), self._drain)
        return self

    def _drain(self) -> None:
        for _ in range(256):
            msg = self.conn.recv_msg()
            if msg is None:
                return
            if msg.get_type() == "BAD_DATA":
                self.bad_data += 1
                continue
            self.received += 1
            if self.handler is not None:
                self.handler(msg)

    def send(self, msg: Any) -> None:
        self.mav.send(msg)

    def close(self) -> None:
        if self._loop is not None:
            self._loop.remove_reader(self.conn.port.fileno())
            self._loop = None
        self.conn.close()


class VehicleEndpoint:
    """MissionServer behind a ``udpin:127.0.0.1:0`` socket, ticked every ``tick_s``."""

    def __init__(self, server: MissionServer, *, key: SigningKey | None = None,
                 policy: LinkPolicy | None = None, link_id: int = 11,
                 tick_s: float = 0.01) -> None:
        self.server = server
        self._key, self._policy, self._link_id = key, policy, link_id
        self.tick_s = tick_s
        self.link: UdpLink | None = None
        self._ticker: asyncio.Task[None] | None = None
        self.frames_sent = 0

    @property
    def port(self) -> int:
        assert self.link is not None
        return self.link.port

    async def __aenter__(self) -> VehicleEndpoint:
        cfg = self.server.config
        self.link = UdpLink("udpin:127.0.0.1:0", source_system=cfg.system_id,
                            source_component=cfg.component_id, key=self._key,
                            policy=self._policy, link_id=self._link_id)
        self.link.handler = self._on_message
        self.link.start()
        self._ticker = asyncio.create_task(self._tick(), name="vehicle-endpoint-tick")
        return self

    async def __aexit__(self, exc_type: type[BaseException] | None,
                        exc: BaseException | None, tb: TracebackType | None) -> None:
        if self._ticker is not None:
            self._ticker.cancel()
            await asyncio.gather(self._ticker, return_exceptions=True)
        if self.link is not None:
            self.link.close()

    def _on_message(self, msg: Any) -> None:
        assert self.link is not None
        for out in self.server.on_message(msg, asyncio.get_running_loop().time()):
            self.frames_sent += 1
            self.link.send(out)

    async def _tick(self) -> None:
        loop = asyncio.get_running_loop()
        next_at = loop.time()
        while True:
            next_at += self.tick_s
            await asyncio.sleep(max(next_at - loop.time(), 0.0))
            assert self.link is not None
            for out in self.server.on_tick(loop.time()):
                self.frames_sent += 1
                self.link.send(out)


async def run_machine(link: UdpLink, machine: Any, *, limit_s: float) -> TransferResult | None:
    """Drive one mission-protocol client over ``link`` with the loop the GCS and the agent use
    (``missions.mavlink.driver.drive``); cancel it if ``limit_s`` runs out."""
    inbox: asyncio.Queue[Any] = asyncio.Queue()
    link.handler = inbox.put_nowait
    try:
        try:
            async with asyncio.timeout(limit_s):
                await drive(machine, inbox=inbox, send=link.send)
        except TimeoutError:
            for out in machine.cancel(asyncio.get_running_loop().time()):
                link.send(out)
    finally:
        link.handler = None
    return machine.result


@dataclass(frozen=True, slots=True, kw_only=True)
class UploadOutcome:
    ok: bool
    attempts: int
    latency_s: float
    failures: tuple[str, ...]
    frames_sent: int = 0  # by the client, every attempt, upload and readback
    frames_repeated: int = 0  # of those, retransmissions


async def upload_with_retries(
    link: UdpLink, rows: Sequence[ItemRow], *, budget_s: float,
    timeouts: ProtocolTimeouts = SHIPPED, target: tuple[int, int] = VEHICLE,
    source: tuple[int, int] = GCS, max_attempts: int = 100,
    after_attempt: Callable[[TransferResult | None], None] = lambda _: None,
) -> UploadOutcome:
    """Whole-upload retries (no readback) until ACCEPTED or ``budget_s`` (wall time) is spent."""
    loop = asyncio.get_running_loop()
    t0 = loop.time()
    failures: list[str] = []
    for attempt in range(1, max_attempts + 1):
        left_s = budget_s - (loop.time() - t0)
        if left_s <= 0.0:
            break
        client = UploadClient(rows, target_system=target[0], target_component=target[1],
                              timeouts=timeouts, source_system=source[0],
                              source_component=source[1])
        result = await run_machine(link, client, limit_s=left_s)
        after_attempt(result)
        if isinstance(result, Succeeded):
            return UploadOutcome(ok=True, attempts=attempt, latency_s=loop.time() - t0,
                                 failures=tuple(failures))
        failures.append(result.describe() if isinstance(result, Failed) else "no result")
    return UploadOutcome(ok=False, attempts=len(failures), latency_s=loop.time() - t0,
                         failures=tuple(failures))


@dataclass(slots=True, kw_only=True)
class LinkEstimate:
    """One lane's round-trip estimate, carried across its uploads (the daemon's RttBook)."""

    rtt: RttEstimate = field(default_factory=lambda: RttEstimate(settings=SHIPPED.rtt))


async def verified_upload(
    link: UdpLink, rows: Sequence[ItemRow], *, estimate: LinkEstimate,
    timeouts: ProtocolTimeouts = SHIPPED, target: tuple[int, int] = VEHICLE,
    source: tuple[int, int] = GCS,
    after_attempt: Callable[[TransferResult | None], None] = lambda _: None,
) -> UploadOutcome:
    """Upload, read back, compare, as gcs/link/transfers.py does, until verified or the replan's
    service bound (planning deadline + transfer budget at the measured round trip) runs out."""
    loop = asyncio.get_running_loop()
    t0 = loop.time()
    budget_s = PLANNING_DEADLINE_S + transfer_budget_s(
        len(rows), estimate.rtt.round_trip_s, floor_s=TRANSFER_FLOOR_S)
    end_s = t0 + budget_s
    failures: list[str] = []
    sent = repeated = attempts = 0
    ids = {"target_system": target[0], "target_component": target[1],
           "source_system": source[0], "source_component": source[1]}
    while loop.time() < end_s:
        attempts += 1
        up = UploadClient(rows, timeouts=timeouts, rtt=estimate.rtt, give_up_at_s=end_s, **ids)
        result = await run_machine(link, up, limit_s=end_s - loop.time() + 0.05)
        estimate.rtt = up.rtt
        sent, repeated = sent + up.frames_sent, repeated + up.frames_repeated
        after_attempt(result)
        if isinstance(result, Failed) and not result.outcome_unknown:
            failures.append(result.describe())
            continue
        if result is None:
            failures.append("no result")
            continue
        back = DownloadClient(timeouts=timeouts, rtt=estimate.rtt, give_up_at_s=end_s, **ids)
        got = await run_machine(link, back, limit_s=end_s - loop.time() + 0.05)
        estimate.rtt = back.rtt
        sent, repeated = sent + back.frames_sent, repeated + back.frames_repeated
        if isinstance(got, Succeeded) and same_rows(got.rows, rows):
            return UploadOutcome(ok=True, attempts=attempts, latency_s=loop.time() - t0,
                                 failures=tuple(failures), frames_sent=sent,
                                 frames_repeated=repeated)
        failures.append("readback: " + (got.describe() if isinstance(got, Failed)
                                        else "differs" if got is not None else "no result"))
    return UploadOutcome(ok=False, attempts=attempts, latency_s=loop.time() - t0,
                         failures=tuple(failures), frames_sent=sent, frames_repeated=repeated)


def mission_rows(n_items: int, *, variant: int) -> tuple[ItemRow, ...]:
    """``n_items`` rows: waypoints (NaN yaw) and one speed change (NaN z); variants differ."""
    items: list[MissionItem] = [
        waypoint(lat_deg=47.397 + 1e-4 * k + 1e-3 * variant, lon_deg=8.545 + 1e-4 * k,
                 alt_rel_m=30.0 + variant, hold_s=float(k % 3))
        for k in range(n_items - 1)
    ]
    items.insert(2, MissionItem(command=MavCmd.DO_CHANGE_SPEED, frame=MavFrame.MISSION,
                                param1=1.0, param2=5.0 + variant, param3=-1.0, z=math.nan))
    return tuple(mission_to_rows(Mission(items=tuple(items))))


def same_rows(a: Sequence[ItemRow], b: Sequence[ItemRow]) -> bool:
    return len(a) == len(b) and all(x.same_content(y) for x, y in zip(a, b))


@dataclass(slots=True, kw_only=True)
class Integrity:
    """Every state the vehicle's mission was seen in, checked against the allowed ones."""

    allowed: tuple[tuple[ItemRow, ...], ...] = ()
    checks: int = 0
    violations: list[str] = field(default_factory=list)

    def check(self, rows: Sequence[ItemRow], when: str) -> None:
        self.checks += 1
        if not any(same_rows(rows, ok) for ok in self.allowed):
            self.violations.append(f"{when}: {len(rows)} rows, neither mission; row by row "
                                   f"(p = previous, n = new): {self._origins(rows)}")

    def _origins(self, rows: Sequence[ItemRow]) -> str:
        def origin(i: int, row: ItemRow) -> str:
            for tag, ok in zip("pn", self.allowed[-2:]):
                if i < len(ok) and row.same_content(ok[i]):
                    return tag
            return "?"

        return "".join(origin(i, r) for i, r in enumerate(rows))

    def on_commit(self, event: MissionReplaced) -> None:
        self.check(event.rows, "commit")


@dataclass(frozen=True, slots=True, kw_only=True)
class LevelResult:
    profile: str
    loss: float
    n: int
    ok_within_slack: int
    ok_within_bound: int
    latency_median_s: float
    latency_p95_s: float
    latency_max_s: float
    attempts_mean: float
    attempts_max: int
    client_frames: int
    client_repeated: int
    vehicle_frames: int
    round_trip_median_s: float
    integrity_checks: int
    violations: int
    violation_examples: list[str]
    counters: dict[str, dict[str, int]]
    signing: dict[str, dict[str, int]]
    failures: list[str]
    wall_s: float

    @property
    def repeated_frac(self) -> float:
        return self.client_repeated / max(self.client_frames, 1)


def _percentile(values: Sequence[float], q: float) -> float:
    if not values:
        return math.nan
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, math.ceil(q * len(ordered)) - 1))]


@dataclass(slots=True, kw_only=True)
class _Lane:
    latencies: list[float] = field(default_factory=list)
    attempts: list[int] = field(default_factory=list)
    round_trips: list[float] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)
    ok_slack: int = 0
    ok_total: int = 0
    frames: int = 0
    repeated: int = 0
    vehicle_frames: int = 0
    checks: int = 0
    violations: list[str] = field(default_factory=list)
    counters: tuple[dict[str, int], dict[str, int]] = ({}, {})
    signing: dict[str, dict[str, int]] = field(default_factory=dict)


async def _run_lane(lane: _Lane, *, index: int, trials: int, imp: Impairment, seed: int,
                    n_items: int, slack_s: float, key: SigningKey | None) -> None:
    missions = (mission_rows(n_items, variant=0), mission_rows(n_items, variant=1))
    integrity = Integrity()
    server = MissionServer(ServerConfig(system_id=VEHICLE[0], component_id=VEHICLE[1]),
                           on_replaced=integrity.on_commit)
    server.load(0, missions[1])
    # Stale datagrams of one trial must be gone before the next uploads the other mission:
    # without opaque mission ids the vehicle could not tell a late item from a fresh one.
    quiet_s = 0.03 + (imp.delay_ms + imp.jitter_ms + imp.reorder_hold_max_ms) / 1000.0
    settle_s = VehicleTimeouts().protocol_s + 0.1  # after a failure: until the vehicle gives up
    estimate = LinkEstimate()
    async with VehicleEndpoint(server, key=key) as vehicle:
        assert vehicle.link is not None
        async with ImpairmentProxy(target=("127.0.0.1", vehicle.port), to_target=imp,
                                   to_client=imp, seed=seed * 1000 + index) as proxy:
            client = UdpLink(f"udpout:127.0.0.1:{proxy.port}", source_system=GCS[0],
                             source_component=GCS[1], key=key, link_id=2).start()
            try:
                for k in range(trials):
                    new = missions[k % 2]
                    integrity.allowed = (tuple(server.stored(0)), new)
                    outcome = await verified_upload(
                        client, new, estimate=estimate,
                        after_attempt=lambda _r: integrity.check(server.stored(0), "attempt"))
                    lane.attempts.append(outcome.attempts)
                    lane.frames += outcome.frames_sent
                    lane.repeated += outcome.frames_repeated
                    lane.round_trips.append(estimate.rtt.srtt_s)
                    if outcome.ok:
                        lane.latencies.append(outcome.latency_s)
                        lane.ok_total += 1
                        lane.ok_slack += outcome.latency_s <= slack_s
                    else:
                        lane.failures.extend(outcome.failures[-2:])
                        await asyncio.sleep(settle_s)
                    await asyncio.sleep(quiet_s)
                    integrity.check(server.stored(0), "after trial")
                c = proxy.counters()
                lane.signing = {"vehicle": asdict(signing_counters(vehicle.link.conn)),
                                "client": asdict(signing_counters(client.conn))}
            finally:
                client.close()
    lane.vehicle_frames = vehicle.frames_sent
    lane.checks, lane.violations = integrity.checks, integrity.violations
    lane.counters = (c.to_target.as_dict(), c.to_client.as_dict())


async def run_level(*, loss: float, n: int, seed: int, n_items: int, extra: Impairment,
                    slack_s: float, key: SigningKey | None, lanes: int = 1,
                    profile: str = "loopback") -> LevelResult:
    """``n`` verified uploads at ``loss`` each way (with ``extra``'s other impairments) on
    ``lanes`` vehicles side by side, each with its own proxy and client."""
    loop = asyncio.get_running_loop()
    t_start = loop.time()
    imp = dataclasses.replace(extra, drop_p=loss)
    per = [n // lanes + (1 if i < n % lanes else 0) for i in range(lanes)]
    done = [_Lane() for _ in per]
    async with asyncio.TaskGroup() as tg:
        for i, (lane, trials) in enumerate(zip(done, per)):
            if trials:
                tg.create_task(_run_lane(lane, index=i, trials=trials, imp=imp, seed=seed,
                                         n_items=n_items, slack_s=slack_s, key=key))
    latencies = [x for lane in done for x in lane.latencies]
    attempts = [x for lane in done for x in lane.attempts]
    trips = [x for lane in done for x in lane.round_trips if math.isfinite(x)]
    up: dict[str, int] = {}
    dn: dict[str, int] = {}
    for lane in done:
        for total, part in zip((up, dn), lane.counters):
            for name, value in part.items():
                total[name] = total.get(name, 0) + value
    return LevelResult(
        profile=profile, loss=loss, n=n, ok_within_slack=sum(x.ok_slack for x in done),
        ok_within_bound=sum(x.ok_total for x in done),
        latency_median_s=statistics.median(latencies) if latencies else math.nan,
        latency_p95_s=_percentile(latencies, 0.95),
        latency_max_s=max(latencies) if latencies else math.nan,
        attempts_mean=statistics.fmean(attempts), attempts_max=max(attempts),
        client_frames=sum(x.frames for x in done), client_repeated=sum(x.repeated for x in done),
        vehicle_frames=sum(x.vehicle_frames for x in done),
        round_trip_median_s=statistics.median(trips) if trips else math.nan,
        integrity_checks=sum(x.checks for x in done),
        violations=sum(len(x.violations) for x in done),
        violation_examples=[v for x in done for v in x.violations][:5],
        counters={"to_target": up, "to_client": dn},
        signing=done[0].signing, failures=[f for x in done for f in x.failures][:10],
        wall_s=loop.time() - t_start,
    )


def table(results: Sequence[LevelResult], slack_s: float) -> str:
    head = ("| link | loss each way | uploads | verified within "
            f"{slack_s:g} s | verified within the bound | p50 s | p95 s | max s | "
            "attempts (mean / max) | client frames | retransmitted | srtt p50 s | "
            "mixed missions |")
    lines = [head, "|" + "---|" * 13]
    for r in results:
        lines.append(
            f"| {r.profile} | {r.loss:.0%} | {r.n} | {r.ok_within_slack / r.n:.0%} | "
            f"{r.ok_within_bound / r.n:.0%} | {r.latency_median_s:.2f} | "
            f"{r.latency_p95_s:.2f} | {r.latency_max_s:.2f} | {r.attempts_mean:.2f} / "
            f"{r.attempts_max} | {r.client_frames} | {r.repeated_frac:.1%} | "
            f"{r.round_trip_median_s:.3f} | {r.violations} |")
    return "\n".join(lines)


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--n", type=int, default=50, help="uploads per loss level")
    p.add_argument("--levels", default="0,10,20,30,40,50",
                   help="loss per direction, %%; empty: none")
    p.add_argument("--radio", action="store_true",
                   help="also the telemetry radio: 300 ms one way, 10%% loss, 57,600 bit/s")
    p.add_argument("--radio-n", type=int, default=None, help="radio uploads (default --n)")
    p.add_argument("--lanes", type=int, default=5, help="vehicles uploading side by side")
    p.add_argument("--items", type=int, default=40)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--slack-s", type=float, default=10.0)
    p.add_argument("--signed", action="store_true", help="sign both ends (one test key)")
    for flag in ("duplicate", "reorder", "corrupt", "delay-ms", "jitter-ms"):
        p.add_argument(f"--{flag}", type=float, default=0.0)
    p.add_argument("--out", type=Path, default=Path("out"))
    p.add_argument("--tag", default="", help="suffix of the JSON file name")
    return p.parse_args(argv)


async def run(args: argparse.Namespace) -> list[LevelResult]:
    extra = Impairment(duplicate_p=args.duplicate, reorder_p=args.reorder,
                       corrupt_p=args.corrupt, delay_ms=args.delay_ms, jitter_ms=args.jitter_ms)
    key = (SigningKey.from_passphrase("bench-lossy test key", source="bench")
           if args.signed else None)
    plan: list[tuple[str, float, Impairment, int]] = [
        ("loopback", float(x) / 100.0, extra, args.n) for x in args.levels.split(",") if x]
    if args.radio:
        plan.append(("radio", RADIO.drop_p, RADIO,
                     args.n if args.radio_n is None else args.radio_n))
    results = []
    for profile, level, imp, n in plan:
        results.append(await run_level(
            loss=level, n=n, seed=args.seed, n_items=args.items, extra=imp,
            slack_s=args.slack_s, key=key, lanes=args.lanes, profile=profile))
        r = results[-1]
        print(f"  {profile} loss {level:.0%}: {r.ok_within_slack}/{r.n} within "
              f"{args.slack_s:g} s, {r.ok_within_bound}/{r.n} verified, p50 "
              f"{r.latency_median_s:.2f} s, retransmitted {r.repeated_frac:.1%}, "
              f"{r.wall_s:.1f} s wall", flush=True)
    return results


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--whole" in argv:
        # The whole replan path (request, plan, upload, status, verify, resume): its own bench.
        from bench.bench_lossy_replan import main as whole

        return whole([a for a in argv if a != "--whole"])
    args = parse_args(argv)
    results = asyncio.run(run(args))
    print(table(results, args.slack_s))
    args.out.mkdir(parents=True, exist_ok=True)
    name = f"bench_lossy{'_' + args.tag if args.tag else ''}.json"
    settings = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    (args.out / name).write_text(json.dumps({
        "settings": settings, "timeouts": asdict(SHIPPED),
        "vehicle_timeouts": asdict(VehicleTimeouts()),
        "python": platform.python_version(), "machine": platform.machine(),
        "levels": [asdict(r) | {"repeated_frac": r.repeated_frac} for r in results],
    }, indent=2))
    print(f"wrote {args.out / name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
