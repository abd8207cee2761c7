"""`gcs demo`: the main job on the embedded default.

Today it replans the `default` scenario once (the paper's Figure 4 situation: series cell loss
207 s into the flight) with the GA, checks the plan against the proven optimum, and draws the
scenario and the plan. The full loop (simulator, onboard agent and GCS daemon as processes over
loopback MAVLink) replaces this as those parts land (issue 7).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="run the main job on the default scenario")
    p.add_argument("--scenario", default="default")
    p.add_argument("--out", type=Path, default=Path("out"))
    p.add_argument("--json", type=Path, default=None, metavar="FILE")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from gcs.console import new_console, print_plan
    from gcs.planning import plan
    from gcs.plots import plot_plan
    from gcs.replan.build import build_problem, situation_from_scenario
    from missions.console import show_scenario
    from missions.loader import load_scenario

    console = new_console()
    args.out.mkdir(parents=True, exist_ok=True)
    show_scenario(args.scenario, plot_path=args.out / f"{args.scenario}_scenario.png",
                  console=console)
    scenario = load_scenario(args.scenario)
    built = build_problem(scenario, situation_from_scenario(scenario))
    cutoff = scenario.replanning.cutoff_m
    ga = plan(built.problem, solver="ga", mods="ABCD", seed=args.seed,
              deadline_s=scenario.replanning.deadline_s, cutoff_m=cutoff)
    exact = plan(built.problem, solver="exact", mods="ABCD", cutoff_m=cutoff, deadline_s=60.0)
    figure = plot_plan(scenario, built, ga, args.out / f"{args.scenario}_replan.png")
    print_plan(scenario, ga, plot=figure, console=console)
    console.print(f"proven optimum over the same nodes: {exact.reward:g} "
                  f"(GA reaches {ga.reward / exact.reward:.1%} in {ga.runtime_s:.2f} s)")
    doc = {"scenario": scenario.name, "ga": ga.to_json(), "exact": exact.to_json(),
           "figures": [str(args.out / f"{args.scenario}_scenario.png"), str(figure)]}
    path = args.json or args.out / "demo.json"
    path.write_text(json.dumps(doc, indent=1))
    console.print(f"wrote {path}")
    return 0 if ga.feasible else 3
