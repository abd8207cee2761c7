"""`gcs`: the composition root. Arguments in, objects built, exit codes out.

Exit codes (missions.exit_codes.ExitCode): OK when done; BAD_INPUT on bad arguments, malformed
input or a listening port another process holds; NO_PLAN when no plan is feasible; INTERRUPTED
on Ctrl-C.
Subcommands register themselves from their own modules (plan here; serve and upload in
gcs.cli.serve, start, bench and demo in gcs.cli.start, .bench and .demo; campaign in
campaigns.cli) so each stays small. Building the parser imports only light modules
(argparse, the solver names, the flag helpers): each handler imports its implementation, so
``gcs --help`` does not load the daemon, the planner or the MAVLink dialect, and ``gcs plan``
does not even load the other subcommands' parser modules.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

from gcs.solvers import (
    DEFAULT_SOLVER, FREE_SOLVERS, GA_SOLVERS, PLAN_SOLVER_HELP, PLAN_SOLVERS,
)
from missions.cli_common import (
    ArgumentError,
    CliParser,
    add_json_option,
    fail,
    json_on_stdout,
    write_json,
)
from missions.errors import MissionsError
from missions.exit_codes import ExitCode
from missions.mavlink.ports import PortInUseError

Handler = Callable[[argparse.Namespace], int]
Registrar = Callable[[argparse._SubParsersAction], None]


class _Parser(CliParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        # Raised, not exited, so main() returns the code (tests call main(argv) in process).
        raise ArgumentError(message, prog=self.prog, usage=self.format_usage())


def _add_plan(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="replan one scenario once and report the plan",
                       description="Replan one scenario once, in process, and report the plan.")
    p.add_argument("--scenario", default="default", help="shipped scenario name or YAML file")
    p.add_argument("--solver", choices=PLAN_SOLVERS, default=None,
                   help=PLAN_SOLVER_HELP + f" (default: {DEFAULT_SOLVER}, or pyvrp+ls with --order free)")
    p.add_argument("--mods", default="ABCD", help="GA modifications: ABCDE, AB, ..., or vanilla")
    p.add_argument("--order", choices=("ordered", "free"), default="ordered",
                   help="ordered: keep the original waypoints' order (default); free: any order")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="the random seed (beam+ga, ga, ga+ls, pyvrp+ls)")
    p.add_argument("--deadline", type=float, default=None, metavar="S",
                   help="wall-clock limit of the search (beam+ga, ga, ga+ls, pyvrp+ls: anytime, default "
                        "the scenario's service deadline, 1.5 s; exact: time limit, default 60 s)")
    add_json_option(p, "the plan")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png",
                   help="also draw the plan to this PNG")
    p.add_argument("--export-problem", type=Path, default=None, metavar="FILE.json",
                   help="also write the problem (for gcs bench op --problem)")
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
    solver = args.solver or ("pyvrp+ls" if args.order == "free" else DEFAULT_SOLVER)
    deadline_s = args.deadline
    if deadline_s is None and solver in (*GA_SOLVERS, *FREE_SOLVERS):
        deadline_s = scenario.replanning.deadline_s  # what gcs serve gives the same scenario
    try:
        result = plan(built.problem, solver=solver, mods=args.mods, order=args.order,
                      seed=args.seed, deadline_s=deadline_s,
                      cutoff_m=scenario.replanning.cutoff_m)
    except ValueError as exc:
        raise ArgumentError(str(exc)) from exc
    if args.plot is not None:
        from gcs.plots import plot_plan

        plot_plan(scenario, built, result, args.plot)
    if args.json is not None:
        write_json({**result.to_json(), "scenario": scenario.name}, args.json)
    if not json_on_stdout(args):
        from gcs.console import print_plan

        print_plan(scenario, result, plot=args.plot)
    return ExitCode.OK if result.feasible else ExitCode.NO_PLAN


BUILTIN_COMMANDS = frozenset({"plan"})  # registered here: no other module needed to parse them


def _registrars() -> list[Registrar]:
    """Every subcommand's registrar, in the order `gcs --help` lists them."""
    from gcs.cli.bench import register as bench
    from gcs.cli.demo import register as demo
    from gcs.cli.serve import register as serve_and_upload
    from gcs.cli.sitl_setup import register as sitl_setup
    from gcs.cli.start import register as start

    # campaigns is the in-process composition root (simulator, agent and planner): no gcs module
    # imports it but this one, lazily, to offer `gcs campaign` (tests/test_architecture.py).
    from campaigns.cli import register as campaign

    return [_add_plan, bench, serve_and_upload, start, demo, sitl_setup, campaign]


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser; for a built-in command (``gcs plan``) the other subcommands' modules, whose
    imports (the daemon, the MAVLink dialect, dask) cost seconds, are not loaded."""
    parser = _Parser(prog="gcs", description="uav-replan ground station: plan, serve, benchmark")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    builtin = bool(argv) and argv[0] in BUILTIN_COMMANDS  # type: ignore[index]
    for register in [_add_plan] if builtin else _registrars():
        register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser(sys.argv[1:] if argv is None else argv).parse_args(argv)
    except ArgumentError as exc:
        return _bad_arguments(exc, "gcs")
    prog = f"gcs {args.command}"
    try:
        return int(args.handler(args))
    except ArgumentError as exc:
        return _bad_arguments(exc, prog)
    except MissionsError as exc:
        return fail(prog, str(exc), ExitCode.BAD_INPUT)
    except PortInUseError as exc:
        return fail(prog, str(exc), ExitCode.BAD_INPUT)
    except KeyboardInterrupt:
        return ExitCode.INTERRUPTED


def _bad_arguments(exc: ArgumentError, prog: str) -> int:
    """argparse's spelling: the usage (when the parser gave one), then ``prog: error: ...``."""
    if exc.usage:
        print(exc.usage, end="", file=sys.stderr)
    return fail(exc.prog or prog, exc.message, ExitCode.BAD_INPUT)


if __name__ == "__main__":
    sys.exit(main())
