"""`gcs demo`: the main job on the embedded default.

Starts the simulator, the onboard agent and the GCS daemon as separate processes on loopback with
the `default` scenario (the paper's Figure 4 fault), sped up; flies it twice at once, without and
with replanning; prints a side-by-side table, writes JSON and a three-panel figure like Figure 4.
Every link is signed with a key made for the run. Exit 128 + N when stopped by signal N (SIGINT,
SIGTERM, SIGHUP), every process it started stopped first.
``--one-shot`` instead replans the scenario once in process (no simulator), in about a second.
"""

from __future__ import annotations

import argparse
import json
import signal
from pathlib import Path
from typing import Any

from missions.cli_common import add_json_option, json_on_stdout, write_json
from missions.exit_codes import ExitCode, killed_by

EXACT_LIMIT_S = 60.0  # the one-shot's exact reference: proves default in about a second


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="fly the default scenario without and with replanning",
                       description="Fly a scenario twice at once on loopback, without and with "
                                   "replanning; with --sitl, beside ArduPilot or PX4 SITL instead; "
                                   "or, with --one-shot, replan it once in process.")
    p.add_argument("--scenario", default="default", help="shipped scenario name or YAML file")
    p.add_argument("--speedup", type=float, default=25.0, metavar="X",
                   help="simulator clock / wall clock (default 25)")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="seed of the simulator and the GA")
    p.add_argument("--out", type=Path, default=Path("out/demo"), metavar="DIR",
                   help="logs, figures and demo.json (demo_one_shot.json, demo_sitl.json) "
                        "go here")
    add_json_option(p, "the demo's record (also written under --out)")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE",
                   help="the figure's path (default under --out)")
    p.add_argument("--one-shot", action="store_true", help="plan once in process, no flight")
    p.add_argument("--sitl", choices=("ardupilot", "px4"), default=None,
                   help="fly beside a real autopilot in SITL instead of the loopback simulator")
    p.add_argument("--sitl-binary", type=Path, default=None, metavar="PATH",
                   help="the SITL binary (default $ARDUPILOT_SITL or $PX4_SITL)")
    p.set_defaults(handler=run)


def _consoles(args: argparse.Namespace) -> tuple[Any, Any]:
    """(report, diagnostics): the report on stdout, silent when stdout carries the JSON;
    progress and notices on stderr."""
    from gcs.console import new_console

    return new_console(quiet=json_on_stdout(args)), new_console(stderr=True)


def _write_record(doc: dict[str, object], path: Path, args: argparse.Namespace) -> None:
    """The record under --out always (the figure and logs are there); --json too if given."""
    path.write_text(json.dumps(doc, indent=1))
    if args.json is not None:
        write_json(doc, args.json)


def run(args: argparse.Namespace) -> int:
    if args.one_shot:
        return _one_shot(args)
    if args.sitl is not None:
        return _sitl(args)
    from gcs.console import print_demo
    from gcs.demo.flights import fly_both
    from gcs.demo.processes import DemoError, Stopped
    from missions.loader import load_scenario

    report, diag = _consoles(args)
    scenario = load_scenario(args.scenario)
    try:
        doc = fly_both(scenario, scenario_ref=args.scenario, out=args.out, speedup=args.speedup,
                       seed=args.seed, plot=args.plot, diag=diag)
    except DemoError as exc:
        diag.print(f"gcs demo: error: demo failed: {exc}", markup=False)
        return ExitCode.INVALID
    except KeyboardInterrupt as exc:
        signum = exc.signum if isinstance(exc, Stopped) else int(signal.SIGINT)
        diag.print(f"stopped by {signal.Signals(signum).name}: every process stopped")
        return killed_by(signum)
    path = args.out / "demo.json"
    _write_record(doc, path, args)
    print_demo(scenario, doc["runs"], console=report)  # type: ignore[arg-type]
    diag.print(f"wrote {path} and {doc['figure']} ({doc['wall_s']:.0f} s)", markup=False)
    return ExitCode.OK


def _sitl(args: argparse.Namespace) -> int:
    from gcs.console import print_demo
    from gcs.sitl.demo import DemoError, SitlError, run_sitl_demo, write
    from missions.cli_common import fail
    from missions.loader import load_scenario

    report, diag = _consoles(args)
    scenario = load_scenario(args.scenario)
    speedup = args.speedup if args.speedup <= 10 else 5.0  # SITL keeps real-time physics
    try:
        doc = run_sitl_demo(scenario, autopilot=args.sitl, binary=args.sitl_binary,
                            speedup=speedup, out=args.out, console=diag)
    except SitlError as exc:
        return fail("gcs demo", str(exc), ExitCode.BAD_INPUT)
    except DemoError as exc:
        diag.print(f"gcs demo: error: demo failed: {exc}", markup=False)
        return ExitCode.INVALID
    except KeyboardInterrupt:
        diag.print("interrupted: every process stopped")
        return ExitCode.INTERRUPTED
    path = args.out / "demo_sitl.json"
    write(doc, path)
    if args.json is not None:
        write_json(doc, args.json)
    print_demo(scenario, doc["runs"], console=report)  # type: ignore[arg-type]
    diag.print(f"wrote {path} ({doc['wall_s']:.0f} s)", markup=False)
    return ExitCode.OK


def _one_shot(args: argparse.Namespace) -> int:
    from gcs.console import print_plan
    from gcs.planning import plan
    from gcs.plots import plot_plan
    from gcs.replan.build import build_problem, situation_from_scenario
    from gcs.solvers import DEFAULT_SOLVER
    from missions.console import show_scenario
    from missions.loader import load_scenario

    report, diag = _consoles(args)
    args.out.mkdir(parents=True, exist_ok=True)
    show_scenario(args.scenario, plot_path=args.out / f"{args.scenario}_scenario.png",
                  console=report)
    scenario = load_scenario(args.scenario)
    built = build_problem(scenario, situation_from_scenario(scenario))
    cutoff = scenario.replanning.cutoff_m
    shipped = plan(built.problem, solver=DEFAULT_SOLVER, mods="ABCD", seed=args.seed,
                   deadline_s=scenario.replanning.deadline_s, cutoff_m=cutoff)
    exact = plan(built.problem, solver="exact", mods="ABCD", cutoff_m=cutoff,
                 deadline_s=EXACT_LIMIT_S)
    figure = plot_plan(scenario, built, shipped,
                       args.plot or args.out / f"{args.scenario}_replan.png")
    print_plan(scenario, shipped, plot=figure, console=report)
    if exact.optimal:
        share = shipped.reward / exact.reward
        report.print(f"proven optimum over the same nodes: {exact.reward:g} "
                     f"({shipped.solver} reaches {share:.1%} in {shipped.runtime_s:.2f} s)")
    else:
        report.print(f"the exact solver's best in {EXACT_LIMIT_S:g} s over the same nodes: "
                     f"{exact.reward:g}, not proved optimal (bound {exact.bound:g}); "
                     f"{shipped.solver} found {shipped.reward:g} in {shipped.runtime_s:.2f} s")
    doc = {"scenario": scenario.name, "plan": shipped.to_json(), "exact": exact.to_json(),
           "figures": [str(args.out / f"{args.scenario}_scenario.png"), str(figure)]}
    path = args.out / "demo_one_shot.json"
    _write_record(doc, path, args)
    diag.print(f"wrote {path}", markup=False)
    return ExitCode.OK if shipped.feasible else ExitCode.NO_PLAN
