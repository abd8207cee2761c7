"""`gcs bench ...`: the planner benchmarks' arguments (ablation, anytime, sweep, op).

Light: rich, the process pool and the benchmarks load in the handlers, from
bench.planner.commands. Tables on stdout, progress and notices on stderr, JSON on disk.
"""

from __future__ import annotations

import argparse
from pathlib import Path

OUT_HELP = "directory for the JSON and figures (default out)"


def register(sub: argparse._SubParsersAction) -> None:
    bench = sub.add_parser("bench", help="planner benchmarks",
                           description="Planner benchmarks: tables on stdout, JSON under --out.")
    kinds = bench.add_subparsers(dest="bench", required=True, metavar="BENCHMARK",
                                 parser_class=type(bench))
    _add_ablation(kinds)
    _add_anytime(kinds)
    _add_sweep(kinds)
    _add_op(kinds)


def _add_ablation(kinds: argparse._SubParsersAction) -> None:
    a = kinds.add_parser("ablation", help="Table 2: trials vanilla..ABCDE against the optimum")
    a.add_argument("--scenario", action="append", default=None,
                   help="scenario name (repeatable; default figure5)")
    a.add_argument("--runs", type=int, default=30, metavar="N", help="seeds per trial (default 30)")
    a.add_argument("--trials", default=None, help="comma-separated mods (default: trials 1-10)")
    a.add_argument("--budget", action="append", default=None, metavar="POPxGEN",
                   help="population x generations (repeatable, same run; default 1000x100)")
    a.add_argument("--out", type=Path, default=Path("out"), help=OUT_HELP)
    a.set_defaults(handler=_ablation)


def _add_anytime(kinds: argparse._SubParsersAction) -> None:
    t = kinds.add_parser("anytime", help="Figure 3: reward against runtime, all cores vs one")
    t.add_argument("--scenario", default="default", help="scenario name or YAML file")
    t.add_argument("--mods", default="ABC", help="GA modifications (default ABC)")
    t.add_argument("--seeds", type=int, default=5, metavar="N",
                   help="seeds per curve; the median is plotted (default 5)")
    t.add_argument("--horizon", type=float, default=30.0, metavar="S",
                   help="longest runtime measured, seconds (default 30)")
    t.add_argument("--out", type=Path, default=Path("out"), help=OUT_HELP)
    t.set_defaults(handler=_anytime)


def _add_sweep(kinds: argparse._SubParsersAction) -> None:
    w = kinds.add_parser("sweep", help="Tables 3-4, Figures 7-9: population x generations, cutoff")
    w.add_argument("--scenario", default="default", help="scenario name or YAML file")
    w.add_argument("--repeats", type=int, default=10, metavar="N",
                   help="runs per (population, generations) cell (default 10)")
    w.add_argument("--pinned", action="store_true", help="also rerun on one pinned core (Table 4)")
    w.add_argument("--redraw", type=Path, metavar="SWEEP.json",
                   help="run nothing: draw the heatmaps of a sweep JSON this command wrote, to "
                        "OUT/<its name>.png")
    w.add_argument("--out", type=Path, default=Path("out"), help=OUT_HELP)
    w.set_defaults(handler=_sweep)


def _add_op(kinds: argparse._SubParsersAction) -> None:
    o = kinds.add_parser("op", help="classic OP instances and our exports: GA, exact, OR-Tools, PyVRP")
    o.add_argument("--solvers", default=None, help="comma-separated: ga, exact, ortools, pyvrp")
    o.add_argument("--time-limits", default="1,5", help="seconds, comma-separated")
    o.add_argument("--instances", default="*", help="glob on instance names")
    o.add_argument("--problem", action="append", type=Path, default=None, metavar="FILE.json",
                   help="an exported problem (gcs plan --export-problem; repeatable): run on "
                        "these instead of the classic instances")
    o.add_argument("--reference-limit", type=float, default=120.0, metavar="S",
                   help="exact solver's time limit for the reference on exported problems")
    o.add_argument("--out", type=Path, default=Path("out"), help=OUT_HELP)
    o.set_defaults(handler=_op)


def _ablation(args: argparse.Namespace) -> int:
    from bench.planner.commands import ablation

    return ablation(args)


def _anytime(args: argparse.Namespace) -> int:
    from bench.planner.commands import anytime

    return anytime(args)


def _sweep(args: argparse.Namespace) -> int:
    from bench.planner.commands import sweep

    return sweep(args)


def _op(args: argparse.Namespace) -> int:
    from bench.planner.commands import op

    return op(args)
