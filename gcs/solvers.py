"""The names of the planner's solvers: one list for `gcs plan`, `gcs serve`, the config and
`gcs.planning` (a light module, so the command lines can offer the choices without importing
the solvers themselves)."""

from __future__ import annotations

SOLVERS: tuple[str, ...] = ("beam+ga", "wide+ga", "ga", "ga+ls", "exact", "greedy")
# What `gcs serve`, `gcs plan` (in the mission's order) and the campaigns use unless told.
DEFAULT_SOLVER = "beam+ga"
# Free order only (any visiting order; `gcs plan --order free`): not for the daemon or the
# campaigns, which keep the mission's order.
FREE_SOLVERS: tuple[str, ...] = ("pyvrp+ls",)
PLAN_SOLVERS: tuple[str, ...] = SOLVERS + FREE_SOLVERS
# The GA and what seeds it: anytime searches that run to a deadline (the scenario's, unless told).
BEAM_SOLVERS: tuple[str, ...] = ("beam+ga", "wide+ga")
GA_SOLVERS: tuple[str, ...] = (*BEAM_SOLVERS, "ga", "ga+ls")

SOLVER_HELP = ("beam+ga (default): a beam search over the mission's order, then the paper's GA "
               "seeded with its best plans; wide+ga: beam+ga with a second beam over every "
               "candidate beyond the cutoff; ga: the paper's GA; ga+ls: GA then our local search; exact: HiGHS MILP; "
               "greedy: best reward per extra Wh first")
PLAN_SOLVER_HELP = (SOLVER_HELP + "; pyvrp+ls (free order only, its default): PyVRP and our "
                    "iterated local search in turn")
