"""The onboard benchmark's flight driver: ``onboard bench`` imports it lazily.

    onboard bench                                   # summary JSON on stdout, flights on stderr
    onboard bench --json out/bench_onboard.json --seeds 6
    .venv/bin/python bench/bench_onboard.py fit-cell   # re-derive the agent's cell model

It flies the simulator, which ``onboard`` may not import, with the campaigns' in-process agent;
the scoring is ``bench.onboard.score``.
The vehicle is the simulator's (``mavlink_sim.SimVehicle``: its physics, gusts, battery truth)
flying the default scenario's original mission; the agent is the campaigns' in-process one
(``campaigns.agent.Agent``: noisy telemetry into ``onboard.monitor`` and ``onboard.policy``).
The fault is the benchmark's own draw (any group or cell, any onset), injected through
``SimVehicle.inject``. The policy is observed, never obeyed, so a flight to cut-off flies its
mission without the final landing and then hovers above base until the pack reaches cut-off:
that is the true end of discharge the prediction made at fault + 60 s is scored against.
The estimator cycle (``cycle_ms_median``) is the 10 s assessment's CPU time.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import functools
import json
import math
import statistics
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from campaigns.agent import Agent, SensorNoise
from mavlink_sim import SimVehicle, world_for
from mavlink_sim.battery import (
    AgingParams,
    PackSpec,
    ParallelCellLoss,
    ParasiticLoad,
    SeriesCellLoss,
    new_pack,
    step,
)
from mavlink_sim.battery.cell import CellParams
from mavlink_sim.battery.faults import Fault
from mavlink_sim.plan import original_rows
from mavlink_sim.vehicle.faults import FlightPenalty, describe, flight_penalty
from mavlink_sim.vehicle.nav_items import Step
from missions.cli_common import add_json_option, fail, json_on_stdout, write_json
from missions.items import ItemRow
from missions.loader import load_scenario
from missions.scenario import BatterySpec, FaultType, Scenario, Wind
from missions.scenario import Fault as ScenarioFault
from bench.onboard.score import FlightOutcome, summarise
from bench.progress import progress_bar
from onboard.estimators.rul import EodPrediction
from onboard.faults import DetectedFault
from onboard.policy import ActionKind

PERIOD_S = 10.0
EOD_AFTER_S = 60.0
GROUND_REST_S = 5.0  # the agent starts from a rested pack, as it would before take-off
SAMPLE_S = 1.0  # telemetry period (the vehicle's physics steps at its own 0.1 s within it)
LONG_LEG_M = 40.0  # a speed loss starts as a leg at least this long begins (it shows cruising)
SPEED_ONSET_BEFORE_S = 900.0


@dataclass(frozen=True, slots=True, kw_only=True)
class InjectedFault:
    type: FaultType
    onset_s: float
    magnitude: float
    arrangement: str = "series"
    sensed: bool = True
    group: int = 0
    cell: int = 0


@dataclass(frozen=True, slots=True, kw_only=True)
class FlightSpec:
    seed: int
    past_flights: int = 60
    wind_force_n: float = 2.5
    wind_from_deg: float = 250.0
    fault: InjectedFault | None = None
    # A pack fault the agent has no type for (a ChargeLoss), applied as is at its onset; the
    # prediction is then taken ``predict_after_s`` after that onset.
    pack_fault: Fault | None = None
    pack_fault_onset_s: float = math.inf
    predict_after_s: float = EOD_AFTER_S
    # The shipped scenarios' pack: 4S4P of 2.2 Ah cells to a 2.5 V cut-off.
    series_cells: int = 4
    parallel_cells: int = 4
    cell_capacity_ah: float = 2.2
    cell_cutoff_v: float = 2.5
    noise: SensorNoise = field(default_factory=SensorNoise)


@dataclass(slots=True)
class FlightRecord:
    spec: FlightSpec
    detections: list[DetectedFault] = field(default_factory=list)
    triggers: list[tuple[float, str, str]] = field(default_factory=list)
    prediction: EodPrediction | None = None
    true_eod_s: float = math.nan
    mission_end_s: float = math.nan
    cycle_s: list[float] = field(default_factory=list)  # per sample (update), CPU s
    assess_s: list[float] = field(default_factory=list)  # the 10 s assessment, CPU s
    assess_wall_s: list[float] = field(default_factory=list)


def bench_scenario(spec: FlightSpec, base: Scenario | None = None) -> Scenario:
    """The default scenario with the flight's pack, age and wind, and no fault of its own."""
    base = base or _default_scenario()
    battery = BatterySpec(series_cells=spec.series_cells, parallel_cells=spec.parallel_cells,
                          cell_capacity_ah=spec.cell_capacity_ah, cell_cutoff_v=spec.cell_cutoff_v)
    vehicle = dataclasses.replace(base.vehicle, battery=battery, past_flights=spec.past_flights)
    return dataclasses.replace(base, vehicle=vehicle, fault=None,
                               wind=Wind(force_n=spec.wind_force_n, from_deg=spec.wind_from_deg))


@functools.cache
def _default_scenario() -> Scenario:
    return load_scenario("default")


def _mission_rows(scenario: Scenario, *, lands: bool) -> tuple[ItemRow, ...]:
    """The original mission; without its final landing for a flight on to cut-off."""
    rows = original_rows(scenario)
    return rows if lands else rows[:-1]


def _injected(fault: InjectedFault, vehicle: SimVehicle) -> tuple[Fault | FlightPenalty, str]:
    """The benchmark's fault as the simulator applies it, and its description."""
    if fault.type is FaultType.CELL_LOSS and fault.arrangement == "series":
        return SeriesCellLoss(group=fault.group), f"series cell loss, group {fault.group}"
    if fault.type is FaultType.CELL_LOSS:
        return (ParallelCellLoss(group=fault.group, cell=fault.cell),
                f"parallel cell loss, group {fault.group} cell {fault.cell}")
    as_scenario = ScenarioFault(type=fault.type, onset_s=fault.onset_s,
                                magnitude=fault.magnitude, sensed=fault.sensed)
    if fault.type is FaultType.PARASITIC_LOAD:
        return ParasiticLoad(current_a=fault.magnitude, sensed=fault.sensed), describe(as_scenario)
    return flight_penalty(as_scenario, vehicle.world.truth), describe(as_scenario)


def fly(spec: FlightSpec, *, agent_until_s: float | None = None, to_cutoff: bool = True,
        max_s: float = 4 * 3600.0) -> FlightRecord:
    """One flight; the agent watches until ``agent_until_s`` (default: fault + 60 s or the end)."""
    scenario = bench_scenario(spec)
    vehicle = SimVehicle(world_for(scenario, fault=False), rng=np.random.default_rng(spec.seed))
    vehicle.replace_mission(_mission_rows(scenario, lands=not to_cutoff))
    agent = Agent(scenario, vehicle, seed=spec.seed, noise=spec.noise)
    record = FlightRecord(spec=spec)
    fault = spec.fault
    onset_s = fault.onset_s if fault is not None else spec.pack_fault_onset_s
    predict_at_s = onset_s + spec.predict_after_s
    until = agent_until_s if agent_until_s is not None else (
        predict_at_s if math.isfinite(onset_s) else math.inf)
    fault_applied, pack_fault_applied, next_assess = False, False, PERIOD_S
    while not vehicle.ended and vehicle.time_s < max_s:
        if vehicle.time_s >= GROUND_REST_S and not vehicle.armed:
            vehicle.arm()
            vehicle.start_mission()
        t = vehicle.time_s
        if fault is not None and not fault_applied and t >= fault.onset_s:
            what, text = _injected(fault, vehicle)
            vehicle.inject(what, description=text)
            fault_applied = True
        if spec.pack_fault is not None and not pack_fault_applied and t >= onset_s:
            vehicle.inject(spec.pack_fault, description="charge loss")
            pack_fault_applied = True
        vehicle.step(SAMPLE_S)
        if vehicle.mission_finished and not math.isfinite(record.mission_end_s):
            record.mission_end_s = vehicle.time_s
        if t > until:
            continue
        _observe(agent, vehicle, record)
        now = vehicle.time_s
        at_eod_point = record.prediction is None and now >= predict_at_s
        if now >= next_assess or at_eod_point:
            c0, w0 = time.thread_time(), time.perf_counter()
            assessment = agent.monitor.assess(now)
            record.assess_s.append(time.thread_time() - c0)
            record.assess_wall_s.append(time.perf_counter() - w0)
            if at_eod_point:
                record.prediction = assessment.battery
            if now >= next_assess:
                next_assess += PERIOD_S
                action = agent.decide_on(assessment, now).action
                if action.kind is not ActionKind.CONTINUE:
                    record.triggers.append((now, action.kind.value, action.reason))
    record.true_eod_s = vehicle.time_s if vehicle.pack.at_cutoff else math.nan
    return record


def _observe(agent: Agent, vehicle: SimVehicle, record: FlightRecord) -> None:
    c0 = time.thread_time()
    new = agent.observe(vehicle)
    record.cycle_s.append(time.thread_time() - c0)
    record.detections += new


def _random_fault(kind: FaultType, rng: np.random.Generator, spec_p: int) -> InjectedFault:
    if kind is FaultType.SPEED_LOSS:
        # A speed loss shows only while cruising, so it starts as a long leg begins.
        starts = long_leg_starts()
        return InjectedFault(type=kind, onset_s=float(rng.choice(starts)),
                             magnitude=float(rng.uniform(0.1, 0.4)))
    onset = float(rng.uniform(150.0, 500.0))
    if kind is FaultType.CELL_LOSS:
        arrangement = "series" if rng.random() < 0.5 else "parallel"
        return InjectedFault(type=kind, onset_s=onset, magnitude=1.0, arrangement=arrangement,
                             group=int(rng.integers(4)), cell=int(rng.integers(spec_p)))
    return InjectedFault(type=kind, onset_s=onset, magnitude=float(rng.uniform(2.0, 10.0)),
                         sensed=bool(rng.random() < 0.5))


@functools.cache
def long_leg_starts() -> tuple[float, ...]:
    """Vehicle times (s) at which a waypoint at least LONG_LEG_M away horizontally becomes the
    current item, flown fault-free in still air (the default flight's own timeline)."""
    spec = FlightSpec(seed=0, wind_force_n=0.0)
    scenario = bench_scenario(spec)
    vehicle = SimVehicle(world_for(scenario, fault=False, gust_sigma_m_s=0.0),
                         rng=np.random.default_rng(0))
    vehicle.replace_mission(_mission_rows(scenario, lands=True))
    starts: list[float] = []
    seq = -1
    while not vehicle.ended and vehicle.time_s < SPEED_ONSET_BEFORE_S:
        if vehicle.time_s >= GROUND_REST_S and not vehicle.armed:
            vehicle.arm()
            vehicle.start_mission()
        vehicle.step(SAMPLE_S)
        if vehicle.armed and vehicle.current_seq != seq:
            seq = vehicle.current_seq
            item = vehicle.items[seq] if seq < len(vehicle.items) else None
            if item is not None and item.step is Step.WAYPOINT and item.has_position:
                e, n, _ = vehicle.position_enu_m
                if math.hypot(item.east_m - e, item.north_m - n) >= LONG_LEG_M:
                    starts.append(vehicle.time_s)
    return tuple(starts)


def outcome(record: FlightRecord) -> FlightOutcome:
    """Score one flight: the first fault isolated at or after the onset, the EOD prediction."""
    spec, fault = record.spec, record.spec.fault
    if fault is None:
        return FlightOutcome(fault_type=None, past_flights=spec.past_flights,
                             false_alarm=bool(record.detections or record.triggers))
    after = [d for d in record.detections if d.detected_s >= fault.onset_s]
    first = after[0] if after else None
    pred = record.prediction
    return FlightOutcome(
        fault_type=fault.type, past_flights=spec.past_flights, onset_s=fault.onset_s,
        true_magnitude=fault.magnitude,
        detected_type=first.type if first else None,
        detected_s=first.detected_s if first else math.nan,
        detected_magnitude=first.magnitude if first else math.nan,
        predicted_eod_s=pred.eod_s if pred else math.nan,
        predicted_at_s=pred.now_s if pred else math.nan,
        true_eod_s=record.true_eod_s,
    )


def bench_flights(*, seeds: int, fault_free: int) -> list[tuple[FlightSpec, bool]]:
    """The benchmark's flights, each with whether it is flown on to cut-off: ``seeds`` per fault
    type (random onset, magnitude, pack age and wind), then ``fault_free`` at 80 past flights in
    3.5 N of wind (flown to the mission's end)."""
    flights: list[tuple[FlightSpec, bool]] = []
    for kind in FaultType:
        for seed in range(seeds):
            rng = np.random.default_rng(1000 * (list(FaultType).index(kind) + 1) + seed)
            spec = FlightSpec(seed=int(rng.integers(1 << 30)),
                              past_flights=int(rng.integers(40, 81)),
                              wind_force_n=float(rng.uniform(1.5, 3.5)),
                              wind_from_deg=float(rng.uniform(0.0, 360.0)))
            spec = FlightSpec(**{**_fields(spec), "fault": _random_fault(kind, rng,
                                                                         spec.parallel_cells)})
            flights.append((spec, True))
    for seed in range(fault_free):
        rng = np.random.default_rng(90_000 + seed)
        spec = FlightSpec(seed=int(rng.integers(1 << 30)), past_flights=80, wind_force_n=3.5,
                          wind_from_deg=float(rng.uniform(0.0, 360.0)))
        flights.append((spec, False))
    return flights


def run_bench(*, seeds: int, fault_free: int, log: bool = True) -> dict[str, object]:
    outcomes: list[FlightOutcome] = []
    cycles: list[float] = []
    assess: list[float] = []
    assess_wall: list[float] = []
    flights = bench_flights(seeds=seeds, fault_free=fault_free)
    bar = progress_bar("onboard bench, flights", len(flights)) if log else \
        contextlib.nullcontext(lambda: None)
    with bar as advance:
        for spec, to_cutoff in flights:
            record = fly(spec, to_cutoff=to_cutoff)
            outcomes.append(outcome(record))
            cycles += record.cycle_s
            assess += record.assess_s
            assess_wall += record.assess_wall_s
            if log:
                _log(outcomes[-1], spec)
            advance()
    # The estimator cycle is the 10 s assessment (RUL + auxiliary), in CPU time: on a shared
    # machine the wall clock also counts the other processes' turns.
    summary = summarise(outcomes, cycle_ms=[1000.0 * c for c in assess])
    if log:
        print(f"assessment median {1000 * statistics.median(assess):.2f} ms CPU "
              f"({1000 * statistics.median(assess_wall):.2f} ms wall, {len(assess)} assessments); "
              f"per-sample update median {1000 * statistics.median(cycles):.3f} ms CPU",
              file=sys.stderr)
    return summary


def _fields(spec: FlightSpec) -> dict[str, object]:
    return {name: getattr(spec, name) for name in spec.__dataclass_fields__}


def _log(o: FlightOutcome, spec: FlightSpec) -> None:
    f = spec.fault
    what = "fault-free" if f is None else (
        f"{f.type.value}/{f.arrangement if f.type is FaultType.CELL_LOSS else ''}"
        f"{'sensed' if f.type is FaultType.PARASITIC_LOAD and f.sensed else ''}"
        f"{'unsensed' if f.type is FaultType.PARASITIC_LOAD and not f.sensed else ''}"
        f" mag {f.magnitude:.2f} at {f.onset_s:.0f}s")
    print(f"{what:40s} age {spec.past_flights:2d} wind {spec.wind_force_n:.1f}N "
          f"detected {o.detected_type and o.detected_type.value} "
          f"+{o.detected_s - o.onset_s:.0f}s mag {o.detected_magnitude:.2f} "
          f"eod {o.predicted_eod_s:.0f} true {o.true_eod_s:.0f} false_alarm {o.false_alarm}",
          file=sys.stderr)


BENCH_FLOOR_V = 2.5  # the datasheet's discharge floor: the characterisation goes down to it
FIT_RATES_C = (0.5, 1.0, 1.5, 2.0, 2.5)  # constant-current discharges to the floor
LOW_SOC_WEIGHT = 3.0
# C/10 for the OCV: slower lets the cell's self-discharge (uncounted) skew soc near empty.
OCV_RATE_DIV = 10.0
FAST_STEP_S = 0.25  # the fast-changing discharge's step


@dataclass(frozen=True, slots=True, kw_only=True)
class CellFit:
    """A new cell's characterisation: the OCV table and the ECM fitted to the discharges."""

    soc_grid: tuple[float, ...]
    ocv_grid_v: tuple[float, ...]
    capacity_ah: float  # charge the OCV discharge delivered to the floor
    r0_ohm: float
    r1_ohm: float
    tau1_s: float
    low_soc_gain: float
    low_soc_rate: float
    tau0_s: float  # the lag of r0's drop behind the current
    rms_mv: float
    low_rms_mv: float  # over the samples below soc 0.1, where a loaded cell meets the floor


def _bench_discharge(currents: list[float], dt_s: float, *, floor_v: float) -> np.ndarray:
    """(current A, terminal V, charge drawn Ah) per step of a NEW simulated cell, to the floor."""
    flat = AgingParams(capacity_spread_new=0.0, capacity_spread_per_flight=0.0,
                       resistance_spread_new=0.0, resistance_spread_per_flight=0.0)
    cell = dataclasses.replace(CellParams(), cutoff_v=floor_v)
    pack = new_pack(PackSpec(series_cells=1, parallel_cells=1, cell=cell, aging=flat),
                    past_flights=0, rng=np.random.default_rng(0))
    rows = []
    for i in currents:
        pack = step(pack, power_w=max(i * pack.voltage_v, 0.0), dt_s=dt_s)
        if pack.at_cutoff:
            break
        rows.append((pack.current_a, pack.voltage_v, pack.charge_drawn_ah))
    return np.array(rows)


def _ecm_voltage(theta: np.ndarray, runs: list[tuple[np.ndarray, np.ndarray, float]],
                 soc_grid: np.ndarray, ocv_grid: np.ndarray) -> np.ndarray:
    """The agent's ECM (cell_model's equations) over each run (current, soc, step),
    concatenated: r0 acts through a lag of tau0 on the current, r1 through the R-C pair."""
    from scipy.signal import lfilter

    from onboard.estimators.cell_model import ocv_from_table

    r0, r1, tau, gain, rate, tau0 = theta
    out = []
    for i, s, dt_s in runs:
        keep = math.exp(-dt_s / tau)
        fast = math.exp(-dt_s / tau0)
        v1 = lfilter([r1 * (1.0 - keep)], [1.0, -keep], i)
        i_fast = lfilter([1.0 - fast], [1.0, -fast], i)
        growth = 1.0 + gain * np.exp(-rate * np.maximum(s, -0.05))
        out.append(ocv_from_table(s, soc_grid, ocv_grid) - i_fast * r0 * growth - v1)
    return np.concatenate(out)


def characterise_cell(*, floor_v: float = BENCH_FLOOR_V, seed: int = 1) -> CellFit:
    """Fit the agent's ECM to a new simulated cell discharged to ``floor_v``.

    The OCV table comes from a C/10 discharge (its small I R drop added back with the fitted
    resistance, two passes), the dynamics from a pulsed 0.2-2.8 C discharge and constant-current
    discharges at ``FIT_RATES_C``, each to the floor: the constant-current ones are what pins
    the resistance's rise near empty, where a loaded cell meets the floor.
    """
    from scipy.optimize import least_squares

    cap = CellParams().capacity_ah
    rested_v = float(_bench_discharge([0.0], 1.0, floor_v=floor_v)[0, 1])
    slow = _bench_discharge([cap / OCV_RATE_DIV] * 40000, 5.0, floor_v=floor_v)
    slow_soc = 1.0 - slow[:, 2] / cap
    near_empty = np.array([0.0025, 0.005, 0.0075, 0.01, 0.015, 0.02, 0.03, 0.04])
    grid = np.unique(np.round(np.concatenate(
        [[slow_soc[-1]], near_empty[near_empty > slow_soc[-1] + 1e-4],
         np.linspace(0.05, 1.0, 39)]), 6))
    rng = np.random.default_rng(seed)
    pulses: list[float] = []
    while len(pulses) < 5000:
        pulses += [float(rng.uniform(0.2, 2.8) * cap)] * int(rng.integers(10, 80))
    # Fast changes (0.25-3 s holds at 0.25 s steps), as gusts and manoeuvres make them: what
    # pins the lag of the fast resistance (a drop that takes about a second to build).
    flicker: list[float] = []
    while len(flicker) < 6000:
        flicker += [float(rng.uniform(0.2, 2.8) * cap)] * int(rng.integers(1, 13))
    steps = [1.0, FAST_STEP_S] + [1.0] * len(FIT_RATES_C)
    discharges = [_bench_discharge(pulses, 1.0, floor_v=floor_v),
                  _bench_discharge(flicker, FAST_STEP_S, floor_v=floor_v)]
    discharges += [_bench_discharge([rate * cap] * 8000, 1.0, floor_v=floor_v)
                   for rate in FIT_RATES_C]
    runs = [(d[:, 0], 1.0 - d[:, 2] / cap, dt) for d, dt in zip(discharges, steps, strict=True)]
    measured = np.concatenate([d[:, 1] for d in discharges])
    # The last tenth of the charge is where a loaded cell meets the floor: weigh it up.
    weight = np.where(np.concatenate([s for _, s, _ in runs]) < 0.15, LOW_SOC_WEIGHT, 1.0)
    theta = np.array([0.055, 0.068, 10.0, 3.0, 37.0, 0.5])
    for _ in range(3):  # OCV with the current fit's resistance added back, then refit
        r0, r1, _, gain, rate, _ = theta
        drop = slow[:, 0] * (r0 * (1.0 + gain * np.exp(-rate * np.maximum(slow_soc, -0.05))) + r1)
        table = np.interp(grid, slow_soc[::-1], (slow[:, 1] + drop)[::-1])
        table[-1] = rested_v  # full: the voltage at rest before the discharge
        fit = least_squares(
            lambda th: weight * (_ecm_voltage(th, runs, grid, table) - measured), theta,
            bounds=([1e-4, 1e-4, 1.0, 0.0, 1.0, 0.01], [1.0, 1.0, 100.0, 200.0, 300.0, 10.0]))
        theta = fit.x
    resid = fit.fun / weight
    low = np.concatenate([s for _, s, _ in runs]) < 0.1
    return CellFit(
        soc_grid=tuple(float(v) for v in grid), ocv_grid_v=tuple(float(v) for v in table),
        capacity_ah=float(slow[-1, 2]), r0_ohm=float(theta[0]), r1_ohm=float(theta[1]),
        tau1_s=float(theta[2]), low_soc_gain=float(theta[3]), low_soc_rate=float(theta[4]),
        tau0_s=float(theta[5]), rms_mv=1000.0 * float(np.sqrt(np.mean(resid**2))),
        low_rms_mv=1000.0 * float(np.sqrt(np.mean(resid[low] ** 2))),
    )


def fit_cell(*, floor_v: float = BENCH_FLOOR_V) -> None:
    """Print the agent's new-cell model as re-derived from a new simulated cell."""
    fit = characterise_cell(floor_v=floor_v)
    print(f"floor {floor_v} V; C/{OCV_RATE_DIV:.0f} capacity to the floor {fit.capacity_ah:.4f} Ah")
    print("_SOC_GRID =", [round(v, 6) for v in fit.soc_grid])
    print("_OCV_GRID_V =", [round(v, 4) for v in fit.ocv_grid_v])
    print(f"r0_ohm={fit.r0_ohm:.4f} r1_ohm={fit.r1_ohm:.4f} tau1_s={fit.tau1_s:.2f} "
          f"low_soc_gain={fit.low_soc_gain:.3f} low_soc_rate={fit.low_soc_rate:.2f} "
          f"tau0_s={fit.tau0_s:.3f}")
    print(f"rms {fit.rms_mv:.1f} mV, below soc 0.1 {fit.low_rms_mv:.1f} mV")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The benchmark's options (shared by ``onboard bench`` and the script)."""
    parser.add_argument("--seeds", type=int, default=4, metavar="N", help="flights per fault type")
    parser.add_argument("--fault-free", type=int, default=20, metavar="N",
                        help="fault-free flights (80 past flights, 3.5 N wind)")
    add_json_option(parser, "the summary")


def run(args: argparse.Namespace) -> int:
    """Fly the benchmark; its summary (indented JSON, the report) on stdout, or as ``--json``
    says (one line on stdout, or FILE); the flights on stderr. The exit code."""
    if args.seeds < 1 or args.fault_free < 0:
        return fail("onboard bench", f"--seeds must be >= 1 and --fault-free >= 0, got "
                                     f"{args.seeds} and {args.fault_free}")
    summary = run_bench(seeds=args.seeds, fault_free=args.fault_free)
    if args.json is not None:
        write_json(summary, args.json)
    if not json_on_stdout(args):
        print(json.dumps(summary, indent=2))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="onboard benchmark; fit-cell re-derives the "
                                                 "agent's cell model")
    parser.add_argument("command", nargs="?", default="run", choices=("run", "fit-cell"),
                        help="run: the benchmark (default); fit-cell: re-derive the cell model")
    add_arguments(parser)
    args = parser.parse_args(argv)
    if args.command == "fit-cell":
        fit_cell()
        return 0
    return run(args)
