"""`gcs`: the composition root. Arguments in, objects built, exit codes out.

Exit codes: 0 done; 2 bad arguments, malformed input or a listening port another process holds;
3 no feasible plan.
Subcommands register themselves from their own modules (plan here; serve/upload, bench, demo,
campaign in theirs) so each stays small.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path

from missions.errors import MissionsError
from missions.mavlink.ports import PortInUseError

EXIT_OK, EXIT_INVALID, EXIT_BAD_INPUT, EXIT_NO_PLAN = 0, 1, 2, 3

Handler = Callable[[argparse.Namespace], int]


class ArgumentError(Exception):
    """Bad arguments: exit 2 with the message."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise ArgumentError(f"{self.prog}: {message}")


def _add_plan(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="replan one scenario once and report the plan")
    p.add_argument("--scenario", default="default", help="shipped scenario name or YAML file")
    p.add_argument("--solver", choices=("ga", "ga+ls", "exact", "greedy"), default="ga",
                   help="ga: the paper's GA; ga+ls: GA then our local search; exact: HiGHS MILP")
    p.add_argument("--mods", default="ABCD", help="GA modifications: ABCDE, AB, ..., or vanilla")
    p.add_argument("--order", choices=("ordered", "free"), default="ordered")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--deadline", type=float, default=None, metavar="S",
                   help="wall-clock limit (GA: anytime; exact: time limit, default 60 s)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png")
    p.add_argument("--export-problem", type=Path, default=None, metavar="FILE.json")
    p.set_defaults(handler=_plan)


def _plan(args: argparse.Namespace) -> int:
    from gcs.planning import plan
    from gcs.replan.build import build_problem, situation_from_scenario
    from missions.loader import load_scenario

    scenario = load_scenario(args.scenario)
    if args.deadline is not None and args.deadline <= 0:
        raise ArgumentError(f"--deadline must be positive, got {args.deadline}")
    try:
        situation = situation_from_scenario(scenario)
    except ValueError as exc:
        raise MissionsError(f"{scenario.source}: replan_point: {exc}") from exc
    built = build_problem(scenario, situation)
    if args.export_problem is not None:
        from gcs.export import export_problem

        export_problem(built.problem, args.export_problem, mods=args.mods,
                       cutoff_m=scenario.replanning.cutoff_m)
    try:
        result = plan(built.problem, solver=args.solver, mods=args.mods, order=args.order,
                      seed=args.seed, deadline_s=args.deadline,
                      cutoff_m=scenario.replanning.cutoff_m)
    except ValueError as exc:
        raise ArgumentError(str(exc)) from exc
    if args.plot is not None:
        from gcs.plots import plot_plan

        plot_plan(scenario, built, result, args.plot)
    if args.json:
        out = result.to_json()
        out["scenario"] = scenario.name
        print(json.dumps(out))
    else:
        from gcs.console import print_plan

        print_plan(scenario, result, plot=args.plot)
    return EXIT_OK if result.feasible else EXIT_NO_PLAN


REGISTRARS: list[Callable[[argparse._SubParsersAction], None]] = [_add_plan]
BUILTIN_COMMANDS = frozenset({"plan"})  # registered by REGISTRARS, here


def _optional_registrars() -> list[Callable[[argparse._SubParsersAction], None]]:
    """Subcommands that live in their own modules (imported lazily to keep start-up quick)."""
    found = []
    # campaigns compose the simulator, the agent and the planner in process; the gcs package
    # itself never imports onboard, so `gcs campaign` is loaded from that package by name.
    for module in ("gcs.bench.cli", "gcs.daemon_cli", "gcs.operator_cli", "gcs.demo",
                   "campaigns.cli"):
        try:
            mod = __import__(module, fromlist=["register"])
        except ModuleNotFoundError as exc:
            if exc.name and module.startswith(exc.name):
                continue
            raise
        found.append(mod.register)
    return found


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser; for a built-in command (``gcs plan``) the other subcommands' modules, whose
    imports (the daemon, the MAVLink dialect, dask) cost seconds, are not loaded."""
    parser = _Parser(prog="gcs", description="uav-replan ground station: plan, serve, benchmark")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    builtin = bool(argv) and argv[0] in BUILTIN_COMMANDS  # type: ignore[index]
    for register in REGISTRARS + ([] if builtin else _optional_registrars()):
        register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser(sys.argv[1:] if argv is None else argv).parse_args(argv)
        return int(args.handler(args))
    except ArgumentError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_BAD_INPUT
    except MissionsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except PortInUseError as exc:
        print(f"gcs: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
