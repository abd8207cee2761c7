"""Fuzzing the GCS daemon and the onboard agent: counts per target.

Run: .venv/bin/python bench/bench_fuzz.py [--n 100000] [--udp-n 20000] [--seed 1]
     [--targets gcs,agent] [--out out/]

Each target is a running service with its real fake peers on 127.0.0.1 (tests/hardening/fuzz.py):
the GCS daemon (GcsDaemon: one udpin link, a fake vehicle holding the original mission, a fake
agent) and the onboard agent (OnboardAgent on MavlinkVehicleLink against a fake PX4 vehicle).
Frames are valid-CRC MAVLink 2 with mutated payloads of the types the target consumes; with
signing on, validly signed on the fuzzer's own stream (2% broken signatures, 2% replays). Rows:
``inject`` hands frames to the link's receive path in process (the bulk); ``udp`` sends them to
the service's port. After each run the target must still be alive and do its job (GCS: a real
request planned and uploaded; agent: follows the vehicle clock, holds the vehicle's mission,
answers LEG_BUDGETS, fresh telemetry samples). Prints a table, writes out/bench_fuzz.json.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")

import argparse  # noqa: E402
import asyncio  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import logging  # noqa: E402
import multiprocessing  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs.services.planjob import warm_up  # noqa: E402
from missions.exit_codes import ExitCode  # noqa: E402
from tests.hardening.fuzz import FuzzReport, fuzz_agent, fuzz_gcs  # noqa: E402
from tests.hardening.signed import KEY  # noqa: E402


def _run(target: str, *, n: int, seed: int, signed: bool, via: str,
         pool: ProcessPoolExecutor) -> FuzzReport:
    key = KEY if signed else None
    if target == "gcs":
        with tempfile.TemporaryDirectory() as tmp:
            return asyncio.run(fuzz_gcs(inputs=n, seed=seed, executor=pool, state_dir=Path(tmp),
                                        key=key, via=via))
    return asyncio.run(fuzz_agent(inputs=n, seed=seed, key=key, via=via))


def _row(r: FuzzReport) -> str:
    reached = "-" if r.reached_handlers is None else str(r.reached_handlers)
    link = "-" if r.refused_at_link is None else str(r.refused_at_link)
    fresh = "-" if r.telemetry_fresh is None else ("yes" if r.telemetry_fresh else "NO")
    return (f"| {r.target} | {r.via} | {'yes' if r.signed else 'no'} | {r.inputs} | {reached} | "
            f"{link} | {r.refusals_logged} | {r.crashes} | {r.hangs} | "
            f"{'yes' if r.alive else 'NO'} | {'yes' if r.still_serving else 'NO'} | {fresh} | "
            f"{r.rate_per_s:,.0f} | {r.max_batch_s * 1000:.1f} |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000, help="inputs per in-process row")
    ap.add_argument("--udp-n", type=int, default=20_000, help="inputs per over-UDP row")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--targets", default="gcs,agent")
    ap.add_argument("--out", type=Path, default=Path("out"))
    args = ap.parse_args(argv)
    targets = [t for t in args.targets.split(",") if t]
    bad = [t for t in targets if t not in ("gcs", "agent")]
    if bad or args.n < 1 or args.udp_n < 0:
        print(f"bench_fuzz: bad arguments: targets {bad or targets}, n {args.n}, "
              f"udp-n {args.udp_n}", file=sys.stderr)
        return ExitCode.BAD_INPUT
    quiet = logging.StreamHandler()  # the tally sees every record; stderr only the fatal ones
    quiet.setLevel(logging.CRITICAL)
    logging.getLogger().addHandler(quiet)
    pool = ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn"))
    for f in [pool.submit(warm_up) for _ in range(2)]:
        f.result(timeout=120)
    runs = [(t, via, signed, args.n if via == "inject" else args.udp_n)
            for t in targets for via in ("inject", "udp") for signed in (False, True)]
    reports: list[FuzzReport] = []
    started = time.monotonic()
    try:
        for target, via, signed, n in runs:
            if n == 0:
                continue
            r = _run(target, n=n, seed=args.seed, signed=signed, via=via, pool=pool)
            reports.append(r)
            print(f"{target} {via} signed={signed}: {r.inputs} inputs, {r.crashes} crashes, "
                  f"{r.hangs} hangs, {r.rate_per_s:,.0f}/s; {r.check}", flush=True)
    finally:
        pool.shutdown(cancel_futures=True)
    print()
    print("| target | via | signed | inputs | reached handlers | refused at link | refusals "
          "logged | crashes | hangs | alive | still serving | telemetry fresh | inputs/s | "
          "max batch ms |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in reports:
        print(_row(r))
    for r in reports:
        if r.crash_samples:
            print(f"\n{r.target} {r.via} signed={r.signed}: {r.crashes} crashes, e.g.")
            for c in r.crash_samples[:2]:
                lines = c.splitlines()
                print("   ", lines[0], "...", lines[-1])
    args.out.mkdir(parents=True, exist_ok=True)
    out = args.out / "bench_fuzz.json"
    out.write_text(json.dumps({
        "n": args.n, "udp_n": args.udp_n, "seed": args.seed, "total_s": time.monotonic() - started,
        "python": platform.python_version(), "machine": platform.machine(),
        "runs": [dataclasses.asdict(r) | {"ok": r.ok} for r in reports]}, indent=1))
    print(f"\nwrote {out} ({time.monotonic() - started:.0f} s)")
    return 0 if all(r.ok for r in reports) else 1


if __name__ == "__main__":
    raise SystemExit(main())
