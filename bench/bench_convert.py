"""Conversion benchmark: a 10,000-item mission through every format (target: each step < 1 s).

Run: .venv/bin/python bench/bench_convert.py [--items N] [--repeat R] [--out out/]
Prints a table and writes out/bench_convert.json. Times are the best of R runs, in seconds,
and include parsing, checking and writing text (not disk I/O).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from missions.commands import MavCmd, MavFrame  # noqa: E402
from missions.formats import Format, dumps, loads, prepare  # noqa: E402
from missions.formats.document import PlanDocument  # noqa: E402
from missions.mission import GeoPoint, Mission, MissionItem, waypoint  # noqa: E402

TARGET_S = 1.0


def make_mission(n_items: int) -> PlanDocument:
    """A lawnmower of waypoints with 7+ decimals, NaN yaw, a speed change every 50 and a jump."""
    items: list[MissionItem] = []
    for k in range(n_items - 1):
        if k % 50 == 25:
            items.append(MissionItem(command=MavCmd.DO_CHANGE_SPEED, frame=MavFrame.MISSION,
                                     param1=1.0, param2=5.0 + k % 7, param3=-1.0, z=math.nan))
        else:
            items.append(waypoint(lat_deg=47.3977419 + (k // 100) * 1.2345678e-4,
                                  lon_deg=8.5455938 + (k % 100) * 2.3456789e-4, alt_rel_m=30.0 + k % 5))
    items.append(MissionItem(command=MavCmd.DO_JUMP, frame=MavFrame.MISSION, param1=1.0, param2=1.0))
    home = GeoPoint(lat_deg=47.3977419, lon_deg=8.5455938, alt_amsl_m=488.0)
    return PlanDocument(mission=Mission(items=tuple(items), home=home))


def best_of(repeat: int, fn: Callable[[], object]) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def convert(text: str, src: Format, dst: Format) -> str:
    doc = loads(text, src, file=f"bench.{src.value}")
    return dumps(prepare(doc, dst, file=f"bench.{src.value}"), dst)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--items", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path("out"))
    args = parser.parse_args(argv)

    doc = make_mission(args.items)
    texts = {fmt: dumps(doc, fmt) for fmt in Format}
    steps: list[tuple[str, Callable[[], object]]] = [
        ("plan -> waypoints", lambda: convert(texts[Format.PLAN], Format.PLAN, Format.WAYPOINTS)),
        ("waypoints -> plan", lambda: convert(texts[Format.WAYPOINTS], Format.WAYPOINTS, Format.PLAN)),
        ("plan -> yaml", lambda: convert(texts[Format.PLAN], Format.PLAN, Format.YAML)),
        ("yaml -> plan", lambda: convert(texts[Format.YAML], Format.YAML, Format.PLAN)),
        ("plan -> geojson", lambda: convert(texts[Format.PLAN], Format.PLAN, Format.GEOJSON)),
        ("geojson -> plan", lambda: convert(texts[Format.GEOJSON], Format.GEOJSON, Format.PLAN)),
    ]
    rows = []
    for name, fn in steps:
        seconds = best_of(args.repeat, fn)
        rows.append({"step": name, "time_s": round(seconds, 4), "under_target": seconds < TARGET_S})
    sizes = {fmt.value: len(texts[fmt].encode()) for fmt in Format}

    print(f"{'step':<20} {'time_s':>8}  (< {TARGET_S:g} s)   items: {args.items}, best of {args.repeat}")
    for row in rows:
        print(f"{row['step']:<20} {row['time_s']:>8.3f}  {'ok' if row['under_target'] else 'SLOW'}")
    print("file sizes: " + ", ".join(f"{k} {v / 1e6:.2f} MB" for k, v in sizes.items()))

    args.out.mkdir(parents=True, exist_ok=True)
    result = {
        "benchmark": "convert", "items": args.items, "repeat": args.repeat, "target_s": TARGET_S,
        "python": sys.version.split()[0], "machine": platform.machine(), "steps": rows,
        "file_size_bytes": sizes, "all_under_target": all(r["under_target"] for r in rows),
    }
    path = args.out / "bench_convert.json"
    path.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {path}")
    return 0 if result["all_under_target"] else 1


if __name__ == "__main__":
    sys.exit(main())
