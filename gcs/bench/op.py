"""`gcs bench op`: solvers on the 49 classic OP instances, gap to BKS and time, per time limit.

A solver is any ``(problem, time_limit_s) -> route | None``; ``SOLVERS`` is the registry the CLI
offers (the GA adds itself there). Every route is re-checked from scratch; an infeasible one
counts as no solution (reward 0, gap 100 %).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

from gcs.replan.op_instances import instance_paths, load_bks, read_instance
from gcs.replan.problem import ReplanProblem

Solver = Callable[[ReplanProblem, float], "list[int] | None"]


def _exact(problem: ReplanProblem, time_limit_s: float) -> list[int] | None:
    from gcs.replan.exact import solve_exact

    return solve_exact(problem, order="free", time_limit_s=time_limit_s).route


def _ortools(problem: ReplanProblem, time_limit_s: float) -> list[int] | None:
    from gcs.replan.baselines import solve_ortools

    return solve_ortools(problem, time_limit_s)


def _pyvrp(problem: ReplanProblem, time_limit_s: float) -> list[int] | None:
    from gcs.replan.baselines import solve_pyvrp

    return solve_pyvrp(problem, time_limit_s)


def _ga(problem: ReplanProblem, time_limit_s: float) -> list[int] | None:
    """The paper's GA (B, C, D; no cutoff: classic instances have no trajectory) in free order."""
    import numpy as np

    from gcs.replan.ga import Mods, solve_ga

    res = solve_ga(problem, mods=Mods.parse("BCD"), rng=np.random.default_rng(0),
                   deadline_s=time_limit_s, order="free")
    return res.route if res.feasible else None


SOLVERS: dict[str, Solver] = {"ga": _ga, "exact": _exact, "ortools": _ortools, "pyvrp": _pyvrp}


def run_op_bench(
    solvers: dict[str, Solver],
    time_limits_s: Sequence[float] = (1.0, 5.0),
    instances: Iterable[Path] | None = None,
    *,
    bks_path: Path | None = None,
    on_row: Callable[[dict[str, object]], None] = lambda row: None,
) -> list[dict[str, object]]:
    """One row per (instance, solver, time limit): reward, BKS, gap %, time s, feasible."""
    paths = list(instance_paths() if instances is None else instances)
    bks = load_bks(bks_path if bks_path is not None else (paths[0].parent.parent / "BKS.json"
                                                           if paths else None))
    rows: list[dict[str, object]] = []
    for path in paths:
        problem = read_instance(path)
        best = bks[path.stem].reward
        for limit in time_limits_s:
            for name, solve in solvers.items():
                t0 = time.perf_counter()
                route = solve(problem, limit)
                elapsed = time.perf_counter() - t0
                feasible = route is not None and not problem.check_route(route, ordered=False)
                reward = problem.route_reward(route) if feasible and route is not None else 0.0
                row: dict[str, object] = {
                    "instance": path.stem, "solver": name, "time_limit_s": limit,
                    "reward": reward, "bks": best, "feasible": feasible,
                    "gap_pct": 100.0 * (best - reward) / best if best > 0 else 0.0,
                    "time_s": elapsed,
                }
                rows.append(row)
                on_row(row)
    return rows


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
        })
    return out


def _print_table(summary: list[dict[str, object]]) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title="Classic OP instances (Tsiligirides 1-3): gap to BKS")
    for col in ("solver", "limit s", "n", "median gap %", "mean gap %", "max gap %",
                "median time s", "optimal hits", "no solution"):
        table.add_column(col, justify="left" if col == "solver" else "right")
    for s in summary:
        table.add_row(
            str(s["solver"]), f"{s['time_limit_s']:g}", str(s["instances"]),
            f"{s['median_gap_pct']:.2f}", f"{s['mean_gap_pct']:.2f}", f"{s['max_gap_pct']:.2f}",
            f"{s['median_time_s']:.2f}", f"{s['optimal_hits']}/{s['instances']}",
            str(s["no_solution"]),
        )
    Console().print(table)


def main(argv: Sequence[str] | None = None, solvers: dict[str, Solver] | None = None) -> int:
    """`gcs bench op [--solvers a,b] [--time-limits 1,5] [--instances GLOB] [--out DIR]`."""
    registry = SOLVERS if solvers is None else solvers
    parser = argparse.ArgumentParser(prog="gcs bench op", description=__doc__.splitlines()[0])
    parser.add_argument("--solvers", default=",".join(registry),
                        help=f"comma-separated, from: {', '.join(registry)}")
    parser.add_argument("--time-limits", default="1,5", help="seconds, comma-separated")
    parser.add_argument("--instances", default="*", help="glob on instance names")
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
    paths = [p for p in instance_paths() if p.match(f"{args.instances}.txt")]
    if not paths:
        parser.error(f"no instance matches {args.instances!r}")
    rows = run_op_bench({n: registry[n] for n in names}, limits, paths)
    summary = summarize(rows)
    _print_table(summary)
    args.out.mkdir(parents=True, exist_ok=True)
    out = args.out / "bench_op.json"
    out.write_text(json.dumps({"rows": rows, "summary": summary}, indent=1))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
