"""Simulator benchmark: a whole sped-up flight with a client consuming its telemetry, then a
flood of hostile frames at a live vehicle.

    .venv/bin/python bench/bench_sim.py                      # default scenario, 60x
    .venv/bin/python bench/bench_sim.py --speedup 100 --fuzz 20000 --out out/bench_sim.json

Part 1 runs ``mavlink-sim run --autostart --exit-on-end`` in its own process and a pymavlink
GCS on 127.0.0.1 that decodes everything it receives. It reports the flight (vehicle seconds),
the wall time, the effective speed-up, and per stream the messages received against the
configured rate times the flight time. Part 2 sends valid-CRC frames with mutated payloads and
garbage datagrams to a fresh vehicle, then checks it still answers and still heartbeats.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import socket
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

import numpy as np  # noqa: E402
from pymavlink import mavutil  # noqa: E402
from rich.console import Console  # noqa: E402
from rich.table import Table  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs.procs import popen_kwargs  # noqa: E402
from missions.mavlink import uav_replan_dialect as mavlink  # noqa: E402
from missions.mavlink.dialect import mavlink_for  # noqa: E402
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID  # noqa: E402
from mavlink_sim.endpoint.fuzz import Fuzzer  # noqa: E402
from mavlink_sim.endpoint.telemetry import DEFAULT_RATES_HZ  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start(args: list[str], gcs_port: int) -> subprocess.Popen[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(
        [sys.executable, "-m", "mavlink_sim", "run", "--gcs-port", str(gcs_port),
         "--companion-port", str(_free_port()), *args],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        **popen_kwargs())  # dies with the benchmark if it is killed


def _client(port: int) -> Any:
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=GCS_SYSTEM_ID,
                                      source_component=GCS_COMPONENT_ID)
    mavlink_for(conn, source_system=GCS_SYSTEM_ID, source_component=GCS_COMPONENT_ID)
    return conn


def flight(scenario: str, speedup: float) -> dict[str, Any]:
    port = _free_port()
    gcs = _client(port)
    proc = _start(["--scenario", scenario, "--speedup", str(speedup), "--autostart",
                   "--exit-on-end"], port)
    counts: Counter[str] = Counter()
    first = last_boot_ms = None
    while proc.poll() is None:
        msg = gcs.recv_match(blocking=True, timeout=0.2)
        if msg is None:
            continue
        kind = msg.get_type()
        if kind == "BAD_DATA":
            continue
        counts[kind] += 1
        if first is None:
            first = time.perf_counter()
            gcs.mav.heartbeat_send(6, 8, 0, 0, 0)
        if kind == "SYSTEM_TIME":
            last_boot_ms = msg.time_boot_ms
    wall = time.perf_counter() - (first or time.perf_counter())
    while (msg := gcs.recv_match(blocking=False)) is not None:
        counts[msg.get_type()] += 1
    stdout, _ = proc.communicate(timeout=10)
    gcs.close()
    outcome = json.loads(stdout.strip().splitlines()[-1])
    flight_s = float(outcome["time_s"])
    streams = []
    for msg_id, hz in DEFAULT_RATES_HZ.items():
        name = mavlink.mavlink_map[msg_id].msgname
        expected = hz * flight_s
        streams.append({"stream": name, "rate_hz": hz, "expected": round(expected),
                        "received": counts.get(name, 0),
                        "ratio": round(counts.get(name, 0) / expected, 3)})
    return {"scenario": scenario, "speedup_requested": speedup, "flight_s": flight_s,
            "wall_s": round(wall, 2), "speedup_effective": round(flight_s / wall, 1),
            "last_system_time_s": None if last_boot_ms is None else last_boot_ms / 1000.0,
            "outcome": outcome["result"], "reason": outcome["reason"],
            "messages_total": sum(counts.values()), "streams": streams,
            "events": {k: counts.get(k, 0) for k in ("STATUSTEXT", "MISSION_ITEM_REACHED",
                                                     "HEARTBEAT")}}


def hostile(count: int, seed: int) -> dict[str, Any]:
    port = _free_port()
    gcs = _client(port)
    proc = _start(["--autostart", "--speedup", "5"], port)
    try:
        assert gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=20) is not None
        gcs.mav.heartbeat_send(6, 8, 0, 0, 0)
        fuzz = Fuzzer(np.random.default_rng(seed))
        t0 = time.perf_counter()
        for k, data in enumerate(fuzz.stream(count)):
            gcs.write(data)
            if k % 200 == 0:
                time.sleep(0.005)
        sent_s = time.perf_counter() - t0
        time.sleep(0.5)
        while gcs.recv_match(blocking=False) is not None:
            pass
        t1 = time.perf_counter()
        gcs.mav.command_long_send(1, 1, 512, 0, 148, 0, 0, 0, 0, 0, 0)
        version = gcs.recv_match(type="AUTOPILOT_VERSION", blocking=True, timeout=5)
        answer_s = time.perf_counter() - t1
        beat = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=3)
        alive = proc.poll() is None
    finally:
        proc.terminate()
        proc.communicate(timeout=10)
        gcs.close()
    return {"frames": count, "send_s": round(sent_s, 2), "still_alive": alive,
            "answers_after_flood": version is not None, "heartbeat_after_flood": beat is not None,
            "answer_latency_s": round(answer_s, 3), "exit_code": proc.returncode}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="default")
    p.add_argument("--speedup", type=float, default=60.0)
    p.add_argument("--fuzz", type=int, default=12_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=ROOT / "out" / "bench_sim.json")
    args = p.parse_args(argv)
    result = {"machine": platform.platform(), "python": platform.python_version(),
              "flight": flight(args.scenario, args.speedup),
              "hostile": hostile(args.fuzz, args.seed)}
    console = Console()
    f = result["flight"]
    table = Table(title=(f"{f['scenario']}: {f['flight_s']:.0f} s flight in {f['wall_s']} s wall"
                         f" = {f['speedup_effective']}x ({f['outcome']})"))
    for col in ("stream", "rate Hz", "expected", "received", "ratio"):
        table.add_column(col, justify="right")
    for s in f["streams"]:
        table.add_row(s["stream"], f"{s['rate_hz']:g}", str(s["expected"]), str(s["received"]),
                      f"{s['ratio']:.3f}")
    console.print(table)
    console.print(f"events: {f['events']}")
    console.print(f"hostile: {result['hostile']}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    console.print(f"wrote {args.out}")
    ok = f["speedup_effective"] >= 50 and result["hostile"]["answers_after_flood"]
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
