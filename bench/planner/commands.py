"""The planner benchmarks' implementations (`gcs bench ...`; the arguments are in gcs.cli.bench).

Tables on stdout; progress and "wrote FILE" notices on stderr; JSON on disk under --out.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import queue
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict
from pathlib import Path

from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from gcs.procs import pool_worker_init
from missions.exit_codes import ExitCode


def _consoles() -> tuple[Console, Console]:
    """(data, diagnostics): tables go to stdout, progress and notices to stderr."""
    return Console(), Console(stderr=True)


# A worker's one-tick-per-step queue back to the parent's progress bar (set by _init_worker).
_ticks: multiprocessing.Queue[int] | None = None


def _init_worker(parent_pid: int, ticks: multiprocessing.Queue[int]) -> None:
    global _ticks
    pool_worker_init(parent_pid)  # dies with the parent, leaves Ctrl-C to it
    _ticks = ticks


def _tick() -> None:
    if _ticks is not None:
        _ticks.put(1)


def _in_worker(err: Console, description: str, total: int, job: Callable[..., object],
               *args: object) -> object:
    """``job(*args)`` in one worker process (its own core when pinned), with a progress bar
    on stderr that advances each time the job calls ``_tick``."""
    ticks: multiprocessing.Queue[int] = multiprocessing.Queue()
    pool = ProcessPoolExecutor(max_workers=1, initializer=_init_worker,
                               initargs=(os.getpid(), ticks))
    try:
        future = pool.submit(job, *args)
        with Progress(console=err, transient=True) as progress:
            task = progress.add_task(description, total=total)
            while True:
                try:
                    ticks.get(timeout=0.25)
                    progress.advance(task)
                except queue.Empty:
                    if future.done():
                        break
        return future.result()
    finally:
        # Never wait for the worker: on Ctrl-C its job dies with this process.
        pool.shutdown(wait=False, cancel_futures=True)


def ablation(args: argparse.Namespace) -> int:
    from bench.planner.ablation import TABLE_1, TRIALS, markdown, parse_budget, run_ablation, write

    console, err = _consoles()
    trials = TRIALS if not args.trials else tuple(t for t in args.trials.split(",") if t)
    try:
        budgets = tuple(parse_budget(b) for b in args.budget) if args.budget else (TABLE_1,)
    except ValueError as exc:
        err.print(f"gcs bench ablation: error: {exc}", markup=False, soft_wrap=True)
        return ExitCode.BAD_INPUT
    for name in args.scenario or ["figure5"]:
        with Progress(console=err, transient=True) as progress:
            task = progress.add_task(f"ablation {name}",
                                     total=len(trials) * len(budgets) * args.runs)
            result = run_ablation(name, runs=args.runs, trials=trials, budgets=budgets,
                                  progress=lambda mods, seed: progress.advance(task))
        # A scenario given as a file is written under its stem, beside the named ones.
        j, m = write(result, args.out, f"ablation_{Path(name).stem}")
        console.print(markdown(result))
        err.print(f"wrote {j} and {m}", markup=False, soft_wrap=True)
    return ExitCode.OK


def _curve_job(scenario: str, mods: str, seeds: int, horizon: float, core: int | None
               ) -> tuple[dict[str, object], float]:
    from bench.planner.anytime import anytime_curve, pin_to_core

    if core is not None:
        pin_to_core(core)
    curve, optimum = anytime_curve(scenario, mods=mods, seeds=seeds, horizon_s=horizon,
                                   pinned_core=core, progress=_tick)
    return asdict(curve), optimum


def anytime(args: argparse.Namespace) -> int:
    console, err = _consoles()
    curves = []
    optimum = 0.0
    # One worker at a time, so the two curves never compete for a core.
    for core in (None, 0):
        where = "unpinned" if core is None else f"core {core}"
        curve, optimum = _in_worker(err, f"anytime {args.scenario} ({where}), seeds",  # type: ignore[misc]
                                    args.seeds, _curve_job, args.scenario, args.mods,
                                    args.seeds, args.horizon, core)
        curves.append(curve)
    table = Table(title=f"anytime on {args.scenario} [{args.mods}], median of {args.seeds} seeds; "
                        f"optimum {optimum:g}")
    table.add_column("runtime s")
    for c in curves:
        table.add_column("one core pinned" if c["pinned_core"] is not None else "unpinned")
    for k, t in enumerate(curves[0]["checkpoints_s"]):
        table.add_row(f"{t:g}", *(f"{c['median_reward'][k]:g}" for c in curves))
    console.print(table)
    args.out.mkdir(parents=True, exist_ok=True)
    doc = {"scenario": args.scenario, "mods": args.mods, "seeds": args.seeds,
           "optimum": optimum, "curves": curves}
    (args.out / "anytime.json").write_text(json.dumps(doc, indent=1))
    _plot_anytime(doc, args.out / "anytime.png")
    err.print(f"wrote {args.out / 'anytime.json'} and {args.out / 'anytime.png'}", markup=False, soft_wrap=True)
    return ExitCode.OK


def _plot_anytime(doc: dict[str, object], path: Path) -> None:
    import matplotlib.pyplot as plt

    from missions.plotting import save

    fig, ax = plt.subplots(figsize=(7, 4))
    for c in doc["curves"]:  # type: ignore[union-attr]
        label = "one core pinned" if c["pinned_core"] is not None else "unpinned"
        ax.step(c["checkpoints_s"], c["median_reward"], where="post", label=label)
    ax.axhline(doc["optimum"], color="k", ls="--", lw=1, label="proven optimum")  # type: ignore[arg-type]
    ax.set_xscale("log")
    ax.set_xlabel("runtime (s)")
    ax.set_ylabel("reward (median over seeds)")
    ax.legend()
    save(fig, path)


def _sweep_job(scenario: str, repeats: int, core: int | None) -> dict[str, object]:
    from bench.planner.anytime import pin_to_core
    from bench.planner.sweep import sweep

    if core is not None:
        pin_to_core(core)
    result = sweep(scenario, repeats=repeats, progress=_tick)
    result["pinned_core"] = core
    return result


def sweep(args: argparse.Namespace) -> int:
    from bench.planner.sweep import GENERATIONS, POPULATIONS, best_under, cutoff_sensitivity
    from bench.planner.sweep_figure import plot_sweep

    console, err = _consoles()
    args.out.mkdir(parents=True, exist_ok=True)
    if args.redraw is not None:
        return _redraw_sweep(args.redraw, args.out, err)
    results = []
    runs = len(POPULATIONS) * len(GENERATIONS) * args.repeats
    for core in (None, 0) if args.pinned else (None,):
        where = "unpinned" if core is None else f"core {core}"
        results.append(_in_worker(err, f"sweep {args.scenario} ({where}), GA runs", runs,
                                  _sweep_job, args.scenario, args.repeats, core))
    for res in results:
        where = "one pinned core" if res["pinned_core"] is not None else "unpinned"
        table = Table(title=f"best settings under 5 s ({where}; optimum {res['optimum']:g})")
        for col in ("n gen", "pop size", "avg time s", "avg reward"):
            table.add_column(col)
        for c in best_under(res, time_limit_s=5.0):
            table.add_row(str(c["generations"]), str(c["population"]), f"{c['mean_time_s']:.2f}",
                          f"{c['mean_reward']:.2f}")
        console.print(table)
        cells = {(c["population"], c["generations"]): c for c in res["cells"]}
        for pop, gens in ((500, 100), (2000, 200)):
            c = cells.get((pop, gens))
            if c:
                console.print(f"Figure 7 pair ({where}): {pop} x {gens}: reward "
                              f"{c['mean_reward']:.2f} in {c['mean_time_s']:.2f} s")
    cut = cutoff_sensitivity(args.scenario, repeats=min(args.repeats, 5))
    table = Table(title="reward against the cutoff c (ABCD)")
    for col in ("c m", "candidates", "mean reward", "optimum over that set", "mean time s"):
        table.add_column(col)
    for r in cut:
        table.add_row(f"{r['cutoff_m']:g}", str(r["candidates"]), f"{r['mean_reward']:.2f}",
                      f"{r['optimum']:g}", f"{r['mean_time_s']:.3f}")
    console.print(table)
    doc = {"sweeps": results, "cutoff": cut}
    (args.out / "sweep.json").write_text(json.dumps(doc, indent=1))
    plot_sweep(results, args.out / "sweep.png")
    err.print(f"wrote {args.out / 'sweep.json'} and {args.out / 'sweep.png'}", markup=False, soft_wrap=True)
    return ExitCode.OK


def _redraw_sweep(source: Path, out: Path, err: Console) -> int:
    from bench.planner.sweep_figure import plot_sweep, read_sweeps

    try:
        results = read_sweeps(source)
    except ValueError as exc:
        err.print(f"gcs bench sweep: error: {exc}", markup=False, soft_wrap=True)
        return ExitCode.BAD_INPUT
    path = plot_sweep(results, out / f"{source.stem}.png")
    err.print(f"wrote {path}", markup=False, soft_wrap=True)
    return ExitCode.OK


def op(args: argparse.Namespace) -> int:
    from bench.planner.op import main as op_main

    argv = ["--time-limits", args.time_limits, "--instances", args.instances,
            "--out", str(args.out)]
    if args.solvers:
        argv += ["--solvers", args.solvers]
    for path in args.problem or []:
        argv += ["--problem", str(path)]
    argv += ["--reference-limit", str(args.reference_limit)]
    return int(op_main(argv))
