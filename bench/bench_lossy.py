"""Mission uploads through the impairment proxy: success rate and latency against loss.

Run: .venv/bin/python bench/bench_lossy.py [--n 50] [--levels 0,10,20,30,40,50] [--signed]
     [--duplicate P] [--reorder P] [--corrupt P] [--delay-ms D] [--jitter-ms J]
     [--timeouts tuned|default] [--out out/]

This bench measures the upload only; ``--whole`` runs bench/bench_lossy_replan.py instead (the
whole replan path: request, plan, upload, status, the agent's verify, resume).

A pymavlink client (UploadClient, whole-upload retries) uploads a 40-item mission to a vehicle
endpoint (MissionServer on a pymavlink ``udpin`` socket on 127.0.0.1) through the proxy, with
the same loss in each direction. Consecutive trials alternate between two missions, so a
partial or mixed mission on the vehicle would show: after every attempt, and on every commit,
the vehicle's rows must be exactly the previous mission or exactly the new one. A trial
succeeds if the upload is ACCEPTED within ``--slack-s`` (10 s); the table also gives the share
within the planner's deadline plus the slack (11.5 s). Prints a table, writes
out/bench_lossy.json.

The endpoint pieces (UdpLink, VehicleEndpoint, run_machine, upload_with_retries) are reused by
tests/missions/mavlink/test_signing.py and tests/mavlink_sim/test_impair.py.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")

import argparse  # noqa: E402
import asyncio  # noqa: E402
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

from mavlink_sim.impair import Impairment, ImpairmentProxy  # noqa: E402
from missions.commands import MavCmd, MavFrame  # noqa: E402
from missions.items import ItemRow, mission_to_rows  # noqa: E402
from missions.mavlink.dialect import mavlink_for  # noqa: E402
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID  # noqa: E402
from missions.mavlink.mission_client import UploadClient  # noqa: E402
from missions.mavlink.mission_server import (  # noqa: E402
    MissionReplaced,
    MissionServer,
    ServerConfig,
)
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
# Loopback answers in well under a millisecond; 50 ms per step is generous there and keeps a
# 40-item upload at 30% loss well inside 10 s. "default" is the mavlink.io/PX4 1.5 s / 250 ms.
TUNED = ProtocolTimeouts(ack_timeout_s=0.1, item_timeout_s=0.05, max_retries=20)
TIMEOUTS = {"tuned": TUNED, "default": ProtocolTimeouts()}
_IDLE_WAKE_S = 0.02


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
            self.link.send(out)

    async def _tick(self) -> None:
        loop = asyncio.get_running_loop()
        next_at = loop.time()
        while True:
            next_at += self.tick_s
            await asyncio.sleep(max(next_at - loop.time(), 0.0))
            assert self.link is not None
            for out in self.server.on_tick(loop.time()):
                self.link.send(out)


async def run_machine(link: UdpLink, machine: Any, *, limit_s: float) -> TransferResult | None:
    """Drive one mission-protocol client over ``link``; cancel it if ``limit_s`` runs out."""
    loop = asyncio.get_running_loop()
    finished = asyncio.Event()

    def feed(msg: Any) -> None:
        for out in machine.on_message(msg, loop.time()):
            link.send(out)
        if machine.done:
            finished.set()

    link.handler = feed
    end_s = loop.time() + limit_s
    try:
        for out in machine.start(loop.time()):
            link.send(out)
        while not machine.done and loop.time() < end_s:
            due = machine.next_deadline_s
            now_s = loop.time()
            wait_s = min(_IDLE_WAKE_S, end_s - now_s,
                         _IDLE_WAKE_S if due is None else max(due - now_s, 0.0))
            try:
                await asyncio.wait_for(finished.wait(), timeout=max(wait_s, 0.0))
            except TimeoutError:
                pass
            for out in machine.on_tick(loop.time()):
                link.send(out)
        if not machine.done:
            for out in machine.cancel(loop.time()):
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


async def upload_with_retries(
    link: UdpLink, rows: Sequence[ItemRow], *, budget_s: float,
    timeouts: ProtocolTimeouts = TUNED, target: tuple[int, int] = VEHICLE,
    source: tuple[int, int] = GCS, max_attempts: int = 100,
    after_attempt: Callable[[TransferResult | None], None] = lambda _: None,
) -> UploadOutcome:
    """Whole-upload retries until ACCEPTED or ``budget_s`` (wall time) is spent."""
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
    loss: float
    n: int
    ok_within_slack: int
    ok_within_deadline_plus_slack: int
    latency_median_s: float
    latency_p95_s: float
    latency_max_s: float
    attempts_mean: float
    attempts_max: int
    integrity_checks: int
    violations: int
    violation_examples: list[str]
    counters: dict[str, dict[str, int]]
    signing: dict[str, dict[str, int]]
    wall_s: float


def _percentile(values: Sequence[float], q: float) -> float:
    if not values:
        return math.nan
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, math.ceil(q * len(ordered)) - 1))]


async def run_level(*, loss: float, n: int, seed: int, n_items: int, extra: Impairment,
                    timeouts: ProtocolTimeouts, slack_s: float, deadline_s: float,
                    key: SigningKey | None, settle_s: float = 0.0) -> LevelResult:
    """One loss level; ``settle_s`` is waited after a failed trial (0: start the next at once)."""
    loop = asyncio.get_running_loop()
    t_start = loop.time()
    missions = (mission_rows(n_items, variant=0), mission_rows(n_items, variant=1))
    integrity = Integrity()
    server = MissionServer(ServerConfig(system_id=VEHICLE[0], component_id=VEHICLE[1],
                                        timeouts=timeouts), on_replaced=integrity.on_commit)
    server.load(0, missions[1])
    imp = Impairment(drop_p=loss, duplicate_p=extra.duplicate_p, reorder_p=extra.reorder_p,
                     corrupt_p=extra.corrupt_p, delay_ms=extra.delay_ms,
                     jitter_ms=extra.jitter_ms)
    # Stale datagrams of one trial must be gone before the next uploads the other mission:
    # without opaque mission ids the vehicle could not tell a late item from a fresh one.
    quiet_s = 0.03 + (extra.delay_ms + extra.jitter_ms + extra.reorder_hold_max_ms) / 1000.0
    latencies: list[float] = []
    attempts: list[int] = []
    ok_slack = ok_total = 0
    async with VehicleEndpoint(server, key=key) as vehicle:
        assert vehicle.link is not None
        async with ImpairmentProxy(target=("127.0.0.1", vehicle.port), to_target=imp,
                                   to_client=imp, seed=seed) as proxy:
            client = UdpLink(f"udpout:127.0.0.1:{proxy.port}", source_system=GCS[0],
                             source_component=GCS[1], key=key, link_id=2).start()
            try:
                for k in range(n):
                    new = missions[k % 2]
                    integrity.allowed = (tuple(server.stored(0)), new)
                    outcome = await upload_with_retries(
                        client, new, budget_s=deadline_s + slack_s, timeouts=timeouts,
                        after_attempt=lambda _r: integrity.check(server.stored(0), "attempt"))
                    attempts.append(outcome.attempts)
                    if not outcome.ok and settle_s > 0.0:
                        # The vehicle may still be re-requesting items of the abandoned upload;
                        # a new client would answer them with the other mission's items.
                        await asyncio.sleep(settle_s)
                    if outcome.ok:
                        latencies.append(outcome.latency_s)
                        ok_total += 1
                        ok_slack += outcome.latency_s <= slack_s
                    await asyncio.sleep(quiet_s)
                    integrity.check(server.stored(0), "after trial")
                c = proxy.counters()
                signing = {"vehicle": asdict(signing_counters(vehicle.link.conn)),
                           "client": asdict(signing_counters(client.conn))}
            finally:
                client.close()
    return LevelResult(
        loss=loss, n=n, ok_within_slack=ok_slack, ok_within_deadline_plus_slack=ok_total,
        latency_median_s=statistics.median(latencies) if latencies else math.nan,
        latency_p95_s=_percentile(latencies, 0.95),
        latency_max_s=max(latencies) if latencies else math.nan,
        attempts_mean=statistics.fmean(attempts), attempts_max=max(attempts),
        integrity_checks=integrity.checks, violations=len(integrity.violations),
        violation_examples=integrity.violations[:5],
        counters={"to_target": c.to_target.as_dict(), "to_client": c.to_client.as_dict()},
        signing=signing, wall_s=loop.time() - t_start,
    )


def _table(results: Sequence[LevelResult], slack_s: float, deadline_s: float) -> str:
    head = (f"{'loss':>5} {'n':>4} {'ok<=' + format(slack_s, 'g') + 's':>9} "
            f"{'ok<=' + format(deadline_s + slack_s, 'g') + 's':>9} {'p50 s':>7} {'p95 s':>7} "
            f"{'max s':>7} {'tries':>6} {'max':>4} {'checks':>6} {'bad':>4} "
            f"{'drop up':>8} {'drop dn':>8}")
    lines = [head]
    for r in results:
        up, dn = r.counters["to_target"], r.counters["to_client"]
        lines.append(
            f"{r.loss:>5.0%} {r.n:>4} {r.ok_within_slack / r.n:>9.1%} "
            f"{r.ok_within_deadline_plus_slack / r.n:>9.1%} {r.latency_median_s:>7.3f} "
            f"{r.latency_p95_s:>7.3f} {r.latency_max_s:>7.3f} {r.attempts_mean:>6.2f} "
            f"{r.attempts_max:>4} {r.integrity_checks:>6} {r.violations:>4} "
            f"{up['dropped'] / max(up['received'], 1):>8.1%} "
            f"{dn['dropped'] / max(dn['received'], 1):>8.1%}")
    return "\n".join(lines)


def abandon_s(timeouts: ProtocolTimeouts) -> float:
    """How long MissionServer keeps re-requesting an item before it abandons the upload."""
    return timeouts.item_timeout_s * (timeouts.max_retries + 1) + 0.1


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--n", type=int, default=50, help="uploads per loss level")
    p.add_argument("--levels", default="0,10,20,30,40,50", help="loss per direction, %%")
    p.add_argument("--items", type=int, default=40)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--deadline-s", type=float, default=1.5)
    p.add_argument("--slack-s", type=float, default=10.0)
    p.add_argument("--timeouts", choices=sorted(TIMEOUTS), default="tuned")
    p.add_argument("--signed", action="store_true", help="sign both ends (one test key)")
    p.add_argument("--settle", action="store_true",
                   help="after a failed trial, wait until the vehicle abandons that upload")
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
    results = []
    for level in (float(x) / 100.0 for x in args.levels.split(",")):
        results.append(await run_level(
            loss=level, n=args.n, seed=args.seed, n_items=args.items, extra=extra,
            timeouts=TIMEOUTS[args.timeouts], slack_s=args.slack_s, deadline_s=args.deadline_s,
            key=key, settle_s=abandon_s(TIMEOUTS[args.timeouts]) if args.settle else 0.0))
        r = results[-1]
        print(f"  loss {level:.0%}: {r.ok_within_slack}/{r.n} within {args.slack_s:g} s, "
              f"p95 {r.latency_p95_s:.3f} s, {r.wall_s:.1f} s wall", flush=True)
    return results


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--whole" in argv:
        # The whole replan path (request, plan, upload, status, verify, resume): its own bench.
        sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
        from bench.bench_lossy_replan import main as whole

        return whole([a for a in argv if a != "--whole"])
    args = parse_args(argv)
    results = asyncio.run(run(args))
    print(_table(results, args.slack_s, args.deadline_s))
    args.out.mkdir(parents=True, exist_ok=True)
    name = f"bench_lossy{'_' + args.tag if args.tag else ''}.json"
    settings = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    (args.out / name).write_text(json.dumps({
        "settings": settings, "timeouts": asdict(TIMEOUTS[args.timeouts]),
        "python": platform.python_version(), "machine": platform.machine(),
        "levels": [asdict(r) for r in results],
    }, indent=2))
    print(f"wrote {args.out / name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
