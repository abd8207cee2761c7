"""`gcs bench op`: solvers on the 49 classic OP instances (gap to BKS) or on our exported problems
(`gcs plan --export-problem`; gap to the exact solver's result at a long time limit), per time limit.

A solver is any ``(problem, time_limit_s) -> route | None``; ``SOLVERS`` is the registry the CLI
offers. Every route is re-checked from scratch against all three limits (distance, time, energy)
and the originals cap; an infeasible one counts as no solution (reward 0, gap 100 %) and is
reported as ``status: infeasible``, a missing one as ``no_solution``.

How the baselines meet three limits: OR-Tools gets one capacity dimension per distinct resource
(all three limits are enforced by its search); PyVRP has two route resources, so distance is its
``max_distance`` and time and energy are folded into one duration, max(time / t_max,
energy / e_max) per arc, which never admits a plan over either limit (a sum of maxima bounds each
sum). Both are then re-checked here on all three; on the classic instances the three resources
are one and the same budget.
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

from bench.planner.op_instances import OpFormatError, instance_paths, load_bks, read_instance
from bench.progress import progress_bar
from gcs.replan.problem import ReplanProblem
from missions.cli_common import CliParser

Solver = Callable[[ReplanProblem, float], "list[int] | None"]


def _exact(problem: ReplanProblem, time_limit_s: float) -> list[int] | None:
    from gcs.replan.exact import solve_exact

    return solve_exact(problem, order="free", time_limit_s=time_limit_s).route


def _ortools(problem: ReplanProblem, time_limit_s: float) -> list[int] | None:
    from bench.planner.ortools_baseline import solve_ortools

    return solve_ortools(problem, time_limit_s, check=False)


def _pyvrp(problem: ReplanProblem, time_limit_s: float) -> list[int] | None:
    from gcs.replan.pyvrp_engine import solve_pyvrp

    return solve_pyvrp(problem, time_limit_s, check=False)


def _ga(problem: ReplanProblem, time_limit_s: float) -> list[int] | None:
    """The paper's GA (B, C, D; no cutoff: classic instances have no trajectory, and exports are
    already cut to their candidates) in free order, seed 0."""
    import numpy as np

    from gcs.replan.ga import Mods, solve_ga

    res = solve_ga(problem, mods=Mods.parse("BCD"), rng=np.random.default_rng(0),
                   deadline_s=time_limit_s, order="free")
    return res.route if res.feasible else None


def _pyvrp_ls(problem: ReplanProblem, time_limit_s: float) -> list[int] | None:
    """Our free-order planner (PyVRP and our iterated local search in turn), seed 0."""
    from gcs.replan.free_plan import solve_free

    return solve_free(problem, seed=0, deadline_s=time_limit_s).route


SOLVERS: dict[str, Solver] = {"ga": _ga, "pyvrp+ls": _pyvrp_ls, "exact": _exact,
                              "ortools": _ortools, "pyvrp": _pyvrp}


def _status(problem: ReplanProblem, route: list[int] | None) -> str:
    if route is None:
        return "no_solution"
    return "infeasible" if problem.check_route(route, ordered=False) else "ok"


def _row(problem: ReplanProblem, name: str, solver: str, limit: float, route: list[int] | None,
         elapsed: float, reference: float) -> dict[str, object]:
    status = _status(problem, route)
    feasible = status == "ok"
    reward = problem.route_reward(route) if feasible and route is not None else 0.0
    row: dict[str, object] = {
        "instance": name, "solver": solver, "time_limit_s": limit, "reward": reward,
        "bks": reference, "feasible": feasible, "status": status,
        "gap_pct": 100.0 * (reference - reward) / reference if reference > 0 else 0.0,
        "time_s": elapsed,
    }
    if route is not None:
        used = problem.route_resources(route).as_array()
        share = used / problem.limits.as_array()
        row["used_share"] = {k: float(v) for k, v in zip(("distance", "time", "energy"), share)}
    return row


def _solve_all(problem: ReplanProblem, name: str, solvers: dict[str, Solver],
               time_limits_s: Sequence[float], reference: float,
               on_row: Callable[[dict[str, object]], None]) -> list[dict[str, object]]:
    rows = []
    for limit in time_limits_s:
        for solver, solve in solvers.items():
            t0 = time.perf_counter()
            route = solve(problem, limit)
            row = _row(problem, name, solver, limit, route, time.perf_counter() - t0, reference)
            rows.append(row)
            on_row(row)
    return rows


def run_op_bench(
    solvers: dict[str, Solver],
    time_limits_s: Sequence[float] = (1.0, 5.0),
    instances: Iterable[Path] | None = None,
    *,
    bks_path: Path | None = None,
    on_row: Callable[[dict[str, object]], None] = lambda row: None,
) -> list[dict[str, object]]:
    """One row per (instance, solver, time limit): reward, BKS, gap %, time s, feasible, status."""
    paths = list(instance_paths() if instances is None else instances)
    bks = load_bks(bks_path if bks_path is not None else (paths[0].parent.parent / "BKS.json"
                                                           if paths else None))
    rows: list[dict[str, object]] = []
    for path in paths:
        rows += _solve_all(read_instance(path), path.stem, solvers, time_limits_s,
                           bks[path.stem].reward, on_row)
    return rows


def run_export_bench(
    solvers: dict[str, Solver],
    problems: Iterable[Path],
    time_limits_s: Sequence[float] = (1.0, 5.0),
    *,
    reference_limit_s: float = 120.0,
    on_row: Callable[[dict[str, object]], None] = lambda row: None,
) -> tuple[list[dict[str, object]], list[dict[str, object]]]:
    """Rows as ``run_op_bench`` on exported problems (free order), and one reference per problem.

    There is no BKS for an export: the exact free-order MILP at ``reference_limit_s`` stands in
    (its proven optimum, or its incumbent with the bound when the limit ends it first).
    """
    from gcs.replan.exact import solve_exact

    rows: list[dict[str, object]] = []
    refs: list[dict[str, object]] = []
    for path in problems:
        problem = ReplanProblem.from_json(json.loads(Path(path).read_text()))
        ref = solve_exact(problem, order="free", time_limit_s=reference_limit_s)
        refs.append({"instance": Path(path).stem, "candidates": len(problem.candidates),
                     "reference": ref.reward, "proven_optimal": ref.optimal, "bound": ref.bound,
                     "time_s": ref.runtime_s, "limit_s": reference_limit_s})
        rows += _solve_all(problem, Path(path).stem, solvers, time_limits_s, ref.reward, on_row)
    return rows, refs


def summarize(rows: list[dict[str, object]]) -> list[dict[str, object]]:
    """Per solver and time limit: median and mean gap %, median time, optimal hits, failures."""
    pairs = {(str(r["solver"]), float(r["time_limit_s"])) for r in rows}  # type: ignore[arg-type]
    keys = sorted(pairs, key=lambda k: (k[1], k[0]))
    out = []
    for solver, limit in keys:
        sel = [r for r in rows if r["solver"] == solver and r["time_limit_s"] == limit]
        gaps = [float(r["gap_pct"]) for r in sel]  # type: ignore[arg-type]
        out.append({
            "solver": solver, "time_limit_s": limit, "instances": len(sel),
            "median_gap_pct": statistics.median(gaps), "mean_gap_pct": statistics.fmean(gaps),
            "max_gap_pct": max(gaps),
            "median_time_s": statistics.median(
                float(r["time_s"]) for r in sel  # type: ignore[arg-type]
            ),
            "optimal_hits": sum(1 for g in gaps if g <= 1e-9),
            "no_solution": sum(1 for r in sel if not r["feasible"]),
            "infeasible": sum(1 for r in sel if r.get("status") == "infeasible"),
        })
    return out


def _print_table(summary: list[dict[str, object]],
                 title: str = "Classic OP instances (Tsiligirides 1-3): gap to BKS") -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title)
    for col in ("solver", "limit s", "n", "median gap %", "mean gap %", "max gap %",
                "median time s", "optimal hits", "no solution"):
        table.add_column(col, justify="left" if col == "solver" else "right")
    for s in summary:
        table.add_row(
            str(s["solver"]), f"{s['time_limit_s']:g}", str(s["instances"]),
            f"{s['median_gap_pct']:.2f}", f"{s['mean_gap_pct']:.2f}", f"{s['max_gap_pct']:.2f}",
            f"{s['median_time_s']:.2f}", f"{s['optimal_hits']}/{s['instances']}",
            f"{s['no_solution']}" + (f" ({s['infeasible']} infeasible)" if s.get("infeasible")
                                     else ""),
        )
    Console().print(table)


def _print_export_rows(rows: list[dict[str, object]], refs: list[dict[str, object]]) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    for ref in refs:
        proof = ("proven optimal" if ref["proven_optimal"]
                 else f"not proven, bound {float(ref['bound']):g}")  # type: ignore[arg-type]
        console.print(f"{ref['instance']}: {ref['candidates']} candidates; exact free order at "
                      f"{ref['limit_s']:g} s: {ref['reference']:g} ({proof}, "
                      f"{float(ref['time_s']):.2f} s)")  # type: ignore[arg-type]
    table = Table(title="Exported problems: gap to the exact free-order reference")
    for col in ("problem", "solver", "limit s", "reward", "reference", "gap %", "time s",
                "status", "binding share"):
        table.add_column(col, justify="left" if col in ("problem", "solver", "status") else "right")
    for r in rows:
        share = r.get("used_share")
        binding = "-" if not isinstance(share, dict) else max(share.items(), key=lambda kv: kv[1])
        table.add_row(str(r["instance"]), str(r["solver"]), f"{r['time_limit_s']:g}",
                      f"{r['reward']:g}", f"{r['bks']:g}", f"{r['gap_pct']:.2f}",
                      f"{r['time_s']:.2f}", str(r["status"]),
                      binding if isinstance(binding, str) else f"{binding[0]} {binding[1]:.1%}")
    console.print(table)


def main(argv: Sequence[str] | None = None, solvers: dict[str, Solver] | None = None) -> int:
    """`gcs bench op [--solvers a,b] [--time-limits 1,5] [--instances GLOB] [--out DIR]`."""
    registry = SOLVERS if solvers is None else solvers
    parser = CliParser(prog="gcs bench op", description=__doc__.splitlines()[0])
    parser.add_argument("--solvers", default=",".join(registry),
                        help=f"comma-separated, from: {', '.join(registry)}")
    parser.add_argument("--time-limits", default="1,5", help="seconds, comma-separated")
    parser.add_argument("--instances", default="*", help="glob on instance names")
    parser.add_argument("--problem", action="append", type=Path, default=None,
                        metavar="FILE.json", help="an exported problem (repeatable); replaces "
                        "the classic instances")
    parser.add_argument("--reference-limit", type=float, default=120.0, metavar="S",
                        help="time limit of the exact reference on exported problems")
    parser.add_argument("--out", type=Path, default=Path("out"))
    args = parser.parse_args(argv)
    names = [s for s in args.solvers.split(",") if s]
    unknown = [s for s in names if s not in registry]
    if unknown:
        parser.error(f"unknown solver(s) {', '.join(unknown)}: one of {', '.join(registry)}")
    try:
        limits = tuple(float(x) for x in args.time_limits.split(","))
    except ValueError:
        parser.error(f"--time-limits must be numbers, got {args.time_limits!r}")
    chosen = {n: registry[n] for n in names}
    args.out.mkdir(parents=True, exist_ok=True)
    if args.problem:
        missing = [str(p) for p in args.problem if not p.is_file()]
        if missing:
            parser.error(f"no such problem file: {', '.join(missing)}")
        with progress_bar("op exports (problem x limit x solver)",
                          len(args.problem) * len(limits) * len(chosen)) as advance:
            rows, refs = run_export_bench(chosen, args.problem, limits,
                                          reference_limit_s=args.reference_limit,
                                          on_row=lambda row: advance())
        summary = summarize(rows)
        _print_export_rows(rows, refs)
        _print_table(summary, "Exported problems: summary")
        out = args.out / "bench_op_exports.json"
        out.write_text(json.dumps({"references": refs, "rows": rows, "summary": summary},
                                  indent=1))
        print(f"wrote {out}", file=sys.stderr)  # a notice: stdout keeps the tables
        return 0
    try:
        paths = [p for p in instance_paths() if p.match(f"{args.instances}.txt")]
    except OpFormatError as exc:
        parser.error(str(exc))
    if not paths:
        parser.error(f"no instance matches {args.instances!r}")
    with progress_bar("op instances (instance x limit x solver)",
                      len(paths) * len(limits) * len(chosen)) as advance:
        rows = run_op_bench(chosen, limits, paths, on_row=lambda row: advance())
    summary = summarize(rows)
    _print_table(summary)
    out = args.out / "bench_op.json"
    out.write_text(json.dumps({"rows": rows, "summary": summary}, indent=1))
    print(f"wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
