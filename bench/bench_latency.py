"""Replan latency on loopback at speed-up 1: request leaving the agent -> new mission
accepted and resumed, with the daemon's deadline at 1.5 s; where the time goes.

Each replan is a fresh flight: the simulator starts from a snapshot just before the `default`
scenario's fault (`--start-at`), the agent and `gcs serve` run as processes, and the daemon is
told which mission the vehicle flies (the snapshot's original mission) through its state file.

    PYTHONPATH=. .venv/bin/python bench/bench_latency.py [--runs 10] [--out out/bench_latency]

Times come from the processes' own log lines (wall clock, ms resolution):
request sent (agent) -> received (GCS) -> planned -> uploaded (GCS) -> resume (agent, after its
download and CRC check). The vehicle accepts the mission when the upload's last item arrives,
between "planned" and "uploaded" (the GCS's readback follows it).
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import sys
import time
from datetime import datetime
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gcs.demo.processes import (  # noqa: E402
    DemoError, bin_path, free_udp_ports, processes, wait_for_line,
)
from missions.plan_items import original_mission  # noqa: E402
from gcs.services.store import MissionRecord, MissionStore  # noqa: E402
from missions.items import Flavour, mission_to_rows, rows_crc32  # noqa: E402
from missions.loader import load_scenario  # noqa: E402
from missions.exit_codes import ExitCode  # noqa: E402

STAMP = re.compile(r"^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3})")


def _stamp(line: str) -> float:
    m = STAMP.match(line)
    if not m:
        raise DemoError(f"no timestamp in {line!r}")
    return datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S,%f").timestamp()


def _first(path: Path, pattern: str) -> tuple[float, str] | None:
    rx = re.compile(pattern)
    for line in path.read_text(errors="replace").splitlines():
        if rx.search(line):
            return _stamp(line), line
    return None


def _field(line: str, key: str) -> float | None:
    m = re.search(rf"\b{key}=([0-9.]+)", line)
    return float(m.group(1)) if m else None


def one_run(k: int, *, scenario_name: str, start_at_s: float, out: Path) -> dict[str, float]:
    scenario = load_scenario(scenario_name)
    run_dir = out / f"run{k:02d}"
    logs = run_dir / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    state = run_dir / "gcs"
    planned = original_mission(scenario)
    rows = mission_to_rows(planned.mission, Flavour.PX4)
    MissionStore(state).put(MissionRecord(
        system_id=1, flavour=Flavour.PX4, scenario=scenario.name, crc32=rows_crc32(rows, Flavour.PX4),
        waypoint_of_row=planned.waypoint_of_item, reached_before=(), kind="original",
        uploaded_unix_s=time.time()))
    gcs_port, agent_port = free_udp_ports(2)
    with processes(logs) as group:
        sim = group.start("sim", [bin_path("mavlink-sim"), "run", "--scenario", scenario_name,
                                  "--speedup", "1", "--start-at", str(start_at_s),
                                  "--link", f"udpout:127.0.0.1:{gcs_port}",
                                  "--link", f"udpout:127.0.0.1:{agent_port}", "--seed", str(k)])
        wait_for_line(sim, r"ready", 30.0)
        serve = group.start("serve", [bin_path("gcs"), "serve", "--connect",
                                      f"udpin:127.0.0.1:{gcs_port}", "--plain", "--scenario",
                                      scenario_name, "--state-dir", str(state),
                                      "--deadline", "1.5"])
        wait_for_line(serve, r"event=vehicle_seen", 30.0)
        agent = group.start("agent", [bin_path("onboard"), "run", "--connect",
                                      f"udpin:127.0.0.1:{agent_port}", "--scenario",
                                      scenario_name])
        wait_for_line(agent, r"event=decision action=(resume|rtl|land)", 90.0)
    sent = _first(agent.log_path, r"event=replan_request_sent")
    resumed = _first(agent.log_path, r"event=decision action=resume")
    received = _first(serve.log_path, r"state=received")
    planned_line = _first(serve.log_path, r"event=replan_planned")
    uploaded = _first(serve.log_path, r"event=mission_uploaded.*request=")
    status = _first(serve.log_path, r"state=uploaded")
    if not (sent and resumed and received and planned_line and uploaded and status):
        raise DemoError(f"run {k}: the replan did not complete; see {logs}")
    return {
        "request_to_resume_s": resumed[0] - sent[0],
        "request_to_received_s": received[0] - sent[0],
        "received_to_planned_s": planned_line[0] - received[0],
        "build_s": _field(planned_line[1], "build_s") or float("nan"),
        "search_s": _field(planned_line[1], "search_s") or float("nan"),
        "upload_s": _field(uploaded[1], "upload_s") or float("nan"),
        "readback_s": _field(uploaded[1], "readback_s") or float("nan"),
        "uploaded_to_resume_s": resumed[0] - status[0],
        "gcs_latency_s": _field(status[1], "latency_s") or float("nan"),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--scenario", default="default")
    ap.add_argument("--start-at", type=float, default=200.0, help="flight s; fault at 207 s")
    ap.add_argument("--out", type=Path, default=Path("out/bench_latency"))
    args = ap.parse_args(argv)
    rows = []
    for k in range(args.runs):
        try:
            rows.append(one_run(k, scenario_name=args.scenario, start_at_s=args.start_at,
                                out=args.out))
        except DemoError as exc:
            print(f"run {k}: {exc}", file=sys.stderr)
        else:
            print(f"run {k}: request -> resume {rows[-1]['request_to_resume_s']:.3f} s")
    if not rows:
        return ExitCode.INVALID
    keys = list(rows[0])
    med = {key: statistics.median(r[key] for r in rows) for key in keys}
    print(f"\n{len(rows)} of {args.runs} replans; medians (s):")
    for key in keys:
        print(f"  {key:24s} {med[key]:8.3f}   max {max(r[key] for r in rows):.3f}")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_latency.json").write_text(json.dumps(
        {"runs": rows, "median": med, "attempted": args.runs}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
