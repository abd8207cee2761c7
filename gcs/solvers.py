"""The names of the planner's solvers: one list for `gcs plan`, `gcs serve`, the config and
`gcs.planning` (a light module, so the command lines can offer the choices without importing
the solvers themselves)."""

from __future__ import annotations

SOLVERS: tuple[str, ...] = ("ga", "ga+ls", "exact", "greedy")

SOLVER_HELP = ("ga: the paper's GA; ga+ls: GA then our local search; exact: HiGHS MILP; "
               "greedy: best reward per extra Wh first")
