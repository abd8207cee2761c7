"""One-shot planning: a scenario (or a built problem) in, a checked plan out, any solver.

Pure orchestration shared by `gcs plan`, the benchmarks, the demo and the daemon.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from gcs.replan.beam import BeamParams, beam_search
from gcs.replan.build import BuiltProblem
from gcs.replan.ga import GAParams, Mods, solve_ga
from gcs.replan.ga.evaluate import make_space
from gcs.replan.greedy import solve_greedy
from gcs.replan.polish import polish_route
from gcs.replan.problem import ReplanProblem
from gcs.solvers import BEAM_SOLVERS, DEFAULT_SOLVER, FREE_SOLVERS, GA_SOLVERS, PLAN_SOLVERS
from gcs.solvers import SOLVERS as SOLVERS  # re-exported: the names the daemon accepts
from missions.resources import Resources

GA_SHARE_OF_GA_LS = 0.7  # of a deadline, what ga+ls gives the GA; the polish has the rest
# Of a deadline, the most beam+ga lets the beam take (it stops there with the plans it has);
# the GA has the rest. Without a deadline the beam walks every column.
BEAM_SHARE_OF_BEAM_GA = 0.6
# The beams of beam+ga and wide+ga. First over the GA's candidates (after mod A's cutoff): a
# plan in any deadline. Then, for wide+ga when the cutoff left candidates out, over every
# candidate, narrower and finer banded: alternates beyond the cutoff that a plan collects on
# the way (on `city` 7 points of reward). Both skip at most BEAM_WINDOW columns between
# waypoints, which keeps the beam's work linear in the mission's length.
BEAM_WINDOW = 64
CUTOFF_BEAM = BeamParams(window=BEAM_WINDOW)
WIDE_BEAM = BeamParams(bins=128, per_bin=2, window=BEAM_WINDOW)
FREE_DEADLINE_S = 1.5  # pyvrp+ls without a deadline: the service deadline of the scenarios


@dataclass(frozen=True, slots=True, kw_only=True)
class PlanOutcome:
    """A plan re-checked from scratch, in the environment's waypoint ids."""

    solver: str
    mods: str
    order: str
    seed: int | None
    feasible: bool
    route: tuple[int, ...]
    waypoints: tuple[str, ...]
    kept: tuple[str, ...]
    dropped: tuple[str, ...]
    added: tuple[str, ...]
    reward: float
    resources_used: Resources
    limits: Resources
    runtime_s: float
    generations: int | None = None
    optimal: bool | None = None
    bound: float | None = None
    gap: float | None = None
    fallback: str | None = None  # "return_to_base" or "land" when no plan is feasible
    extra: dict[str, object] = field(default_factory=dict)

    def to_json(self) -> dict[str, object]:
        out: dict[str, object] = {
            "solver": self.solver, "mods": self.mods, "order": self.order, "seed": self.seed,
            "feasible": self.feasible, "reward": self.reward, "waypoints": list(self.waypoints),
            "kept": list(self.kept), "dropped": list(self.dropped), "added": list(self.added),
            "resources_used": self.resources_used.to_json(), "limits": self.limits.to_json(),
            "runtime_s": self.runtime_s, "generations": self.generations,
        }
        if self.solver == "exact":
            out.update(optimal=self.optimal, bound=self.bound, gap=self.gap)
        if not self.feasible:
            out["fallback"] = self.fallback
            out["result"] = ("no feasible plan: return to base directly"
                             if self.fallback == "return_to_base" else "no feasible plan: land now")
        out.update(self.extra)
        return out


def fallback_for(problem: ReplanProblem) -> str:
    """With no plan: go home directly if that fits the limits, otherwise land where you are."""
    return "return_to_base" if not problem.check_route([], ordered=False) else "land"


def outcome(problem: ReplanProblem, route: list[int] | None, *, solver: str, mods: str,
            order: str, seed: int | None, runtime_s: float, **extra: object) -> PlanOutcome:
    ids = problem.node_ids
    originals = [ids[i] for i in problem.originals]
    route = list(route or [])
    problems = problem.check_route(route, ordered=order == "ordered") if route else (
        problem.check_route([], ordered=False))
    feasible = not problems
    visited = [ids[i] for i in route]
    used = problem.route_resources(route) if route or feasible else Resources(
        distance_m=0.0, time_s=0.0, energy_wh=0.0)
    return PlanOutcome(
        solver=solver, mods=mods, order=order, seed=seed, feasible=feasible,
        route=tuple(route), waypoints=tuple(visited),
        kept=tuple(w for w in originals if w in visited),
        dropped=tuple(w for w in originals if w not in visited),
        added=tuple(w for w in visited if w not in originals),
        reward=problem.route_reward(route) if feasible else 0.0,
        resources_used=used, limits=problem.limits, runtime_s=runtime_s,
        fallback=None if feasible else fallback_for(problem),
        **extra,  # type: ignore[arg-type]
    )


def plan(problem: ReplanProblem, *, solver: str = DEFAULT_SOLVER, mods: str = "ABCD",
         order: str = "ordered", seed: int = 0, deadline_s: float | None = None,
         params: GAParams | None = None, cutoff_m: float | None = None,
         max_generations: int | None = None) -> PlanOutcome:
    """Solve with the named solver; mod A (cutoff) applies to every solver that is asked for it
    (wide+ga's second beam looks beyond the cutoff, and its GA searches the beams' waypoints too).

    ``pyvrp+ls`` plans in free order only (``deadline_s`` defaults to 1.5 s for it)."""
    if solver not in PLAN_SOLVERS:
        raise ValueError(f"unknown solver {solver!r}: one of {', '.join(PLAN_SOLVERS)}")
    if solver in FREE_SOLVERS and order != "free":
        raise ValueError(f"solver {solver} plans in free order only (order 'free', not {order!r})")
    parsed = Mods.parse(mods)
    params = params or GAParams(**({"cutoff_m": cutoff_m} if cutoff_m is not None else {}))
    if solver == "pyvrp+ls":
        import gcs.replan.free_plan  # noqa: F401 - PyVRP loads before the deadline's clock starts
    t0 = time.perf_counter()
    space = problem.within_cutoff(params.cutoff_m) if "A" in str(parsed) else problem
    if solver in GA_SOLVERS:
        rng = np.random.default_rng(seed)
        polishing = solver == "ga+ls" and order == "ordered"
        ga_deadline_s = (deadline_s * GA_SHARE_OF_GA_LS if polishing and deadline_s is not None
                         else deadline_s)
        extra: dict[str, object] = {}
        seeds: list[list[int]] = []
        search, ga_mods = problem, parsed
        if solver in BEAM_SOLVERS:
            if order != "ordered":
                raise ValueError(f"solver {solver} plans in the mission's order only (order "
                                 f"'ordered', not {order!r})")
            wide = solver == "wide+ga" and len(space.candidates) < len(problem.candidates)
            seeds, beam_reward = _beam_seeds(problem, space, t0, deadline_s, wide=wide)
            extra["beam_reward"] = beam_reward
            if wide:
                # The GA searches its candidates and the waypoints of the beams' plans.
                used = np.array([node for route in seeds for node in route], dtype=np.int64)
                search = replace(problem, candidates=np.union1d(space.candidates, used))
                ga_mods = replace(parsed, cutoff=False)
            if deadline_s is not None:
                ga_deadline_s = max(deadline_s - (time.perf_counter() - t0), 0.0)
        res = solve_ga(search, params=params, mods=ga_mods, rng=rng, deadline_s=ga_deadline_s,
                       max_generations=max_generations, order=order,  # type: ignore[arg-type]
                       seed_routes=seeds)
        route = res.route if res.feasible else None
        extra.update(stop_reason=res.stop_reason, restarts=res.restarts)
        if polishing and route is not None:
            polished = polish_route(space, route, stop_at_s=(
                None if deadline_s is None else t0 + deadline_s))
            extra["ga_reward"] = res.reward
            route = polished
        return outcome(problem, route, solver=solver, mods=str(parsed), order=order, seed=seed,
                       runtime_s=time.perf_counter() - t0, generations=res.generations,
                       extra=extra)
    if solver == "pyvrp+ls":
        from gcs.replan.free_plan import solve_free

        res_f = solve_free(space, seed=seed, deadline_s=deadline_s or FREE_DEADLINE_S)
        return outcome(problem, res_f.route, solver=solver, mods=str(parsed), order=order,
                       seed=seed, runtime_s=time.perf_counter() - t0,
                       extra={"stages": [{"solver": s.solver, "reward": s.reward,
                                          "seconds": s.seconds} for s in res_f.stages]})
    if solver == "exact":
        from gcs.replan.exact import solve_exact  # scipy's MILP: loaded only when asked for

        res_e = solve_exact(space, order=order, time_limit_s=deadline_s or 60.0)  # type: ignore[arg-type]
        return outcome(problem, res_e.route, solver="exact", mods=str(parsed), order=order,
                       seed=None, runtime_s=res_e.runtime_s, optimal=res_e.optimal,
                       bound=res_e.bound, gap=res_e.gap)
    route = solve_greedy(space)
    return outcome(problem, route, solver="greedy", mods=str(parsed), order="ordered", seed=None,
                   runtime_s=time.perf_counter() - t0)


def _beam_seeds(problem: ReplanProblem, search: ReplanProblem, t0: float,
                deadline_s: float | None, *, wide: bool) -> tuple[list[list[int]], float]:
    """The beams' best plans as routes (over ``search``, the GA's candidates, then with ``wide``
    over every candidate of ``problem``) and the best one's reward."""
    stop = None if deadline_s is None else t0 + BEAM_SHARE_OF_BEAM_GA * deadline_s
    routes: list[list[int]] = []
    beams = [(search, CUTOFF_BEAM), *([(problem, WIDE_BEAM)] if wide else [])]
    for over, params in beams:
        space = make_space(over)
        routes += [space.route(mask) for mask in beam_search(space, params=params,
                                                             stop_at_s=stop)]
    return routes, max((problem.route_reward(r) for r in routes), default=0.0)


def route_ids(built: BuiltProblem, result: PlanOutcome) -> list[str]:
    """START, the plan's waypoints, base: the route to turn into mission items."""
    p = built.problem
    return [p.node_ids[p.start], *result.waypoints, p.node_ids[p.goal]]
