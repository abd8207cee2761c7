"""Battery benchmark: the float port against progpy (speed and voltage error, same run) and the
pack sizing figures the mission is planned around.

    .venv/bin/python bench/bench_battery.py            # needs progpy for the comparison rows
    .venv/bin/python bench/bench_battery.py --rounds 9 --out out/bench_battery.json

Speed is steps per second, the median over interleaved rounds (port and progpy alternate, so
both see the same machine load). A progpy "step" is ``next_state`` plus ``output``, what a
simulator loop needs; the 12-cell progpy row uses its vectorised state. Sizing rows give the
time and load energy to cut-off at constant power, median and worst over several seeds.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mavlink_sim.battery import (  # noqa: E402
    PackSpec,
    SeriesCellLoss,
    apply_fault,
    endurance,
    new_pack,
    step,
)
from mavlink_sim.battery.progpy_ref import (  # noqa: E402
    Trace,
    discharge_port,
    discharge_progpy,
    flight_like_cell_power_w,
    make_progpy_cell,
    progpy_available,
    progpy_version,
)

DT_S = 0.02  # 50 Hz physics


def _port_stepper(series: int, parallel: int) -> Callable[[int], float]:
    spec = PackSpec(series_cells=series, parallel_cells=parallel)
    start = new_pack(spec, past_flights=60, rng=np.random.default_rng(1))
    power = 15.0 * series * parallel

    def run(n: int) -> float:
        state = start
        t0 = time.perf_counter()
        for _ in range(n):
            state = step(state, power_w=power, dt_s=DT_S)
        return n / (time.perf_counter() - t0)

    return run


def _progpy_stepper(cells: int) -> Callable[[int], float]:
    model = make_progpy_cell()
    x0 = model.initialize()
    if cells > 1:
        x0 = model.StateContainer({k: np.full(cells, float(x0[k])) for k in model.states})
    u = model.InputContainer({"i": 4.0 if cells == 1 else np.full(cells, 4.0)})

    def run(n: int) -> float:
        x = x0
        t0 = time.perf_counter()
        for _ in range(n):
            x = model.next_state(x, u, DT_S)
            model.output(x)
        return n / (time.perf_counter() - t0)

    return run


def speed(rounds: int, steps: int, with_progpy: bool) -> dict[str, float]:
    runners = {
        "port 1 cell": _port_stepper(1, 1),
        "port 4S3P": _port_stepper(4, 3),
        "port 6S2P": _port_stepper(6, 2),
    }
    if with_progpy:
        runners["progpy 1 cell"] = _progpy_stepper(1)
        runners["progpy 12 cells (vectorised)"] = _progpy_stepper(12)
    samples: dict[str, list[float]] = {name: [] for name in runners}
    for _ in range(rounds):
        for name, run in runners.items():
            samples[name].append(run(steps))
    return {name: statistics.median(values) for name, values in samples.items()}


def _max_error(reference: Trace, port: Trace) -> float:
    n = min(len(reference.voltage_v), len(port.voltage_v))
    ref = np.array(reference.voltage_v[:n])
    return float(np.max(np.abs(np.array(port.voltage_v[:n]) - ref) / ref))


def accuracy() -> list[dict[str, float | str]]:
    rows: list[dict[str, float | str]] = []
    loads: list[tuple[str, Callable[[float], float], bool]] = [
        ("constant 4 A", lambda t: 4.0, False),
        ("flight-like 7-21 W", flight_like_cell_power_w, True),
    ]
    for label, load, is_power in loads:
        reference = discharge_progpy(load=load, load_is_power=is_power, dt_s=0.1)
        for dt_s in (0.02, 0.1, 1.0):
            port = discharge_port(load=load, load_is_power=is_power, dt_s=dt_s)
            rows.append({
                "load": label,
                "port_dt_s": dt_s,
                "max_voltage_error_pct": 100.0 * _max_error(reference, port),
                "cutoff_time_progpy_s": reference.cutoff_time_s,
                "cutoff_time_port_s": port.cutoff_time_s,
            })
    return rows


def sizing(seeds: int) -> list[dict[str, float | str | int]]:
    rows: list[dict[str, float | str | int]] = []
    for series, parallel in ((4, 3), (4, 4), (6, 2), (6, 3)):
        for flights in (0, 40, 80):
            for power_w in (150.0, 180.0, 200.0):
                for fault in ("none", "series cell loss"):
                    times, energies = [], []
                    for seed in range(seeds):
                        pack = new_pack(PackSpec(series_cells=series, parallel_cells=parallel),
                                        past_flights=flights, rng=np.random.default_rng(seed))
                        if fault != "none":
                            pack = apply_fault(pack, SeriesCellLoss(group=0))
                        left = endurance(pack, power_w=power_w, dt_s=1.0)
                        times.append(left.time_s)
                        energies.append(left.energy_wh)
                    rows.append({
                        "layout": f"{series}S{parallel}P", "past_flights": flights,
                        "power_w": power_w, "fault": fault,
                        "time_to_cutoff_s_median": statistics.median(times),
                        "time_to_cutoff_s_worst": min(times),
                        "energy_wh_median": statistics.median(energies),
                        "energy_wh_worst": min(energies),
                    })
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--out", default="out/bench_battery.json")
    args = parser.parse_args(argv)

    with_progpy = progpy_available()
    rates = speed(args.rounds, args.steps, with_progpy)
    print(f"steps per second at dt {DT_S} s (median of {args.rounds} rounds x {args.steps})")
    for name, rate in rates.items():
        print(f"  {name:30s} {rate:12,.0f} /s  {1e6 / rate:8.1f} us/step")
    ratios: dict[str, float] = {}
    if with_progpy:
        ratios = {
            "port 1 cell / progpy 1 cell": rates["port 1 cell"] / rates["progpy 1 cell"],
            "port 4S3P / progpy 12 cells vectorised":
                rates["port 4S3P"] / rates["progpy 12 cells (vectorised)"],
            "port 4S3P / (progpy 1 cell / 12)": rates["port 4S3P"] * 12 / rates["progpy 1 cell"],
        }
        for name, ratio in ratios.items():
            print(f"  {name:42s} {ratio:6.1f}x")
    flight_steps = 20 * 60 / DT_S
    realtime = 20 * 60 / (flight_steps / rates["port 4S3P"])
    print(f"  a 20-minute flight at 50 Hz: battery alone runs {realtime:,.0f}x real time")

    accuracy_rows = accuracy() if with_progpy else []
    if accuracy_rows:
        print("\nport vs progpy, one cell, full discharge (progpy Euler at 0.1 s)")
        for row in accuracy_rows:
            print(f"  {row['load']:20s} port dt {row['port_dt_s']:5.2f} s  max |dV|/V "
                  f"{row['max_voltage_error_pct']:.3f} %  cut-off {row['cutoff_time_port_s']:.0f}"
                  f" s vs {row['cutoff_time_progpy_s']:.0f} s")

    sizing_rows = sizing(args.seeds)
    print("\ntime and load energy to cut-off at constant power "
          f"(median / worst of {args.seeds} seeds)")
    for row in sizing_rows:
        print(f"  {row['layout']:5s} {row['past_flights']:3d} flights {row['power_w']:5.0f} W "
              f"{row['fault']:17s} {row['time_to_cutoff_s_median']:6.0f} / "
              f"{row['time_to_cutoff_s_worst']:6.0f} s  {row['energy_wh_median']:5.1f} / "
              f"{row['energy_wh_worst']:5.1f} Wh")

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
        "progpy_version": progpy_version() if with_progpy else None,
        "dt_s": DT_S,
        "steps_per_s_median": rates,
        "ratios": ratios,
        "realtime_factor_20min_50hz_4s3p": realtime,
        "accuracy": accuracy_rows,
        "sizing": sizing_rows,
    }, indent=2))
    print(f"\nwrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
