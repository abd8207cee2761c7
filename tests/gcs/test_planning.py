"""Every plan any solver returns is feasible when re-checked from scratch, on random scenarios.

Random environments (rectangular buildings, waypoints, base, hover point, limits) go through the
real scenario and environment dataclasses and ``build_problem``; each returned plan is then checked
against the geometry and the performance model, never against the solver's own matrices: it
starts at the hover point, ends at base, repeats no waypoint, every leg of the flown polyline
stays out of the inflated buildings, and distance, time and energy recomputed along that polyline
(plus the dwell at each waypoint) are within the limits, as is the originals cap.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gcs.planning import PlanOutcome, plan, route_ids
from gcs.replan.build import BuiltProblem, build_problem, situation_from_scenario
from gcs.replan.ga import GAParams
from gcs.replan.problem import ReplanProblem
from missions.environment import Building, Environment, Site
from missions.geometry import points_inside
from missions.loader import load_scenario
from missions.performance import dwell_resources, segment_resources
from missions.resources import Resources
from missions.scenario import ReplanPoint, Scenario
from missions.trajectory import route_polyline
from tests.gcs.replan.conftest import make_problem

_CELL_M = 100.0
_GRID = 3
_ALT_M = 30.0
_SMALL_GA = GAParams(population_size=60, generations=12)
# Relative slack of the from-scratch re-check: float sums in a different order.
_REL_TOL = 1e-6
_BASELINES = tuple(name for name, module in (("ortools", "ortools"), ("pyvrp", "pyvrp"))
                   if importlib.util.find_spec(module) is not None)


@lru_cache(maxsize=1)
def _template() -> Scenario:
    return load_scenario("default")


@dataclass(frozen=True, slots=True, kw_only=True)
class _Draw:
    buildings: list[tuple[int, float, float, float, float, float]]  # cell, de, dn, w, h, height
    points: list[tuple[float, float]]
    n_originals: int
    next_index: int
    share: float  # of the remaining originals' need beyond the direct flight home
    extra: tuple[float, float, float]  # per resource, added to ``share``
    mods: str


@st.composite
def _draws(draw: st.DrawFn) -> _Draw:
    cells = draw(st.lists(st.integers(0, _GRID * _GRID - 1), max_size=6, unique=True))
    coord = st.floats(0.0, _CELL_M * _GRID, allow_nan=False)
    buildings = [(c, draw(st.floats(-10, 10)), draw(st.floats(-10, 10)),
                  draw(st.floats(8, 45)), draw(st.floats(8, 45)), draw(st.floats(40, 90)))
                 for c in cells]
    points = draw(st.lists(st.tuples(coord, coord), min_size=6, max_size=12))
    n_originals = draw(st.integers(2, 6))
    return _Draw(buildings=buildings, points=points, n_originals=n_originals,
                 next_index=draw(st.integers(0, n_originals - 2)),
                 share=draw(st.floats(-0.1, 1.2)),
                 extra=(draw(st.floats(0.0, 0.4)), draw(st.floats(0.0, 0.4)),
                        draw(st.floats(0.0, 0.4))),
                 mods=draw(st.sampled_from(["ABCD", "BCD", "vanilla"])))


def _environment(d: _Draw, template: Environment) -> Environment:
    buildings = []
    for k, (cell, de, dn, w, h, height) in enumerate(d.buildings):
        ce = (cell % _GRID + 0.5) * _CELL_M + de
        cn = (cell // _GRID + 0.5) * _CELL_M + dn
        footprint = np.array([[ce - w / 2, cn - h / 2], [ce + w / 2, cn - h / 2],
                              [ce + w / 2, cn + h / 2], [ce - w / 2, cn + h / 2]])
        buildings.append(Building(id=f"B{k:02d}", height_m=height, footprint_enu_m=footprint))
    env = replace(template, name="random", buildings=tuple(buildings), waypoints=(),
                  base=Site(id="BASE", east_m=1.0, north_m=1.0, alt_m=0.0),
                  area_enu_m=(0.0, _CELL_M * _GRID, 0.0, _CELL_M * _GRID), trajectories={})
    # Buildings stay inside their cells (at least 5 m from each edge after the margin), so the
    # free space is connected; points inside an inflated building are dropped.
    xy = np.array(d.points)
    free = ~env.blocked_points(xy)
    sites = tuple(Site(id=f"W{k:02d}", east_m=float(e), north_m=float(n), alt_m=_ALT_M)
                  for k, (e, n) in enumerate(xy[free]))
    return replace(env, waypoints=sites)


def _scenario(d: _Draw) -> Scenario | None:
    """A random scenario: the template's vehicle, wind and settings; None if too few points."""
    template = _template()
    env = _environment(d, template.environment)
    if len(env.waypoints) < 4:
        return None
    ids = tuple(w.id for w in env.waypoints)
    n_orig = min(d.n_originals, len(ids) - 2)
    hover = env.waypoints[-1]  # the last free point is the hover point, not a waypoint
    env = replace(env, waypoints=env.waypoints[:-1], trajectories={"random": ids[:n_orig]})
    point = ReplanPoint(east_m=hover.east_m, north_m=hover.north_m, alt_m=_ALT_M,
                        next_index=min(d.next_index, n_orig - 2), elapsed_s=100.0,
                        limits=Resources(distance_m=1e9, time_s=1e9, energy_wh=1e9))
    return replace(template, name="random", environment=env, trajectory_name="random",
                   waypoint_ids=ids[:n_orig], replan_point=point, fault=None)


def _built(d: _Draw) -> tuple[Scenario, BuiltProblem] | None:
    """Build once, then set each limit to the direct flight home plus ``share + extra`` of what
    the remaining originals need beyond it (a negative share: not even the direct flight fits)."""
    scenario = _scenario(d)
    if scenario is None:
        return None
    built = build_problem(scenario, situation_from_scenario(scenario))
    p = built.problem
    need = p.route_resources([int(i) for i in p.originals]).as_array()
    direct = p.route_resources([]).as_array()
    share = d.share + np.array(d.extra)
    limit = np.where(share >= 0, direct + share * np.maximum(need - direct, 0.0),
                     direct * (1 + share))
    limits = Resources(**dict(zip(("distance_m", "time_s", "energy_wh"),
                                  (float(x) for x in limit))))
    return scenario, replace(built, problem=replace(p, limits=limits))


def _recheck(scenario: Scenario, built: BuiltProblem, out: PlanOutcome) -> list[str]:
    """Problems with a plan, from the geometry and the performance model alone."""
    env = scenario.environment
    p = built.problem
    problems = []
    ids = route_ids(built, out)
    hover = scenario.replan_point
    assert hover is not None
    if ids[0] != "START" or ids[-1] != env.base.id:
        problems.append(f"route {ids} does not run START -> {env.base.id}")
    visited = ids[1:-1]
    if len(set(visited)) != len(visited):
        problems.append(f"repeated waypoint in {visited}")
    allowed = {w.id for w in env.waypoints} - set(scenario.waypoint_ids[:hover.next_index])
    if not set(visited) <= allowed:
        problems.append(f"visits unknown or already visited waypoints {set(visited) - allowed}")
    line = route_polyline(built.nodes, ids)
    if not np.allclose(line[0], [hover.east_m, hover.north_m, hover.alt_m]):
        problems.append(f"starts at {line[0]}, not at the hover point")
    if not np.allclose(line[-1], env.base.enu_m):
        problems.append(f"ends at {line[-1]}, not at base")
    # Legs: sample every segment at 0.25 m and test against each inflated building (1 cm slack).
    a, b = line[:-1, :2], line[1:, :2]
    steps = np.linspace(0.0, 1.0, 2 + int(np.ceil(np.linalg.norm(b - a, axis=1).max() / 0.25)))
    samples = (a[:, None] + steps[None, :, None] * (b - a)[:, None]).reshape(-1, 2)
    for building, poly in zip(env.obstacles(), env.inflated_obstacles(extra_m=-0.01)):
        if points_inside(samples, poly).any():
            problems.append(f"a leg enters building {building.id}")
    params = scenario.vehicle.planner_params
    condition = situation_from_scenario(scenario).condition
    d, t, e = (float(x.sum()) for x in segment_resources(line[:-1], line[1:], params, condition))
    for w in visited:
        _, dt, de = dwell_resources(env.dwell_s(w, scenario.replanning.dwell_s), params, condition)
        t, e = t + dt, e + de
    used = np.array([d, t, e])
    lim = p.limits.as_array()
    if np.any(used > lim * (1 + _REL_TOL) + 1e-9):
        problems.append(f"uses {used.tolist()} over the limits {lim.tolist()}")
    if p.max_originals is not None:
        kept = len(set(visited) & set(scenario.waypoint_ids[hover.next_index:]))
        if kept > p.max_originals:
            problems.append(f"keeps {kept} originals, more than {p.max_originals}")
    return problems


_RUNS = (("beam+ga", "ordered"), ("ga", "ordered"), ("ga+ls", "ordered"), ("exact", "ordered"), ("exact", "free"),
         ("greedy", "ordered"), ("pyvrp+ls", "free"))
_DEADLINE_S = {"exact": 5.0, "pyvrp+ls": 0.2}  # the others: their own


def _check_all(d: _Draw, runs: tuple[tuple[str, str], ...]) -> int:
    made = _built(d)
    if made is None:
        return 0
    scenario, built = made
    checked = 0
    for solver, order in runs:
        out = plan(built.problem, solver=solver, mods=d.mods, order=order, seed=0,
                   deadline_s=_DEADLINE_S.get(solver), params=_SMALL_GA)
        if not out.feasible:
            assert out.waypoints == () and out.fallback in ("return_to_base", "land")
            continue
        assert _recheck(scenario, built, out) == [], (solver, order, out.waypoints)
        checked += 1
    return checked


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_draws())
def test_every_solver_plan_is_feasible_from_scratch(d: _Draw) -> None:
    """beam+ga, ga, ga+ls, exact (ordered, free), greedy and pyvrp+ls (free): every plan passes the
    from-scratch check."""
    _check_all(d, _RUNS)


def _baseline(name: str, problem_limit_s: float):  # type: ignore[no-untyped-def]
    from bench.planner.ortools_baseline import solve_ortools
    from gcs.replan.pyvrp_engine import solve_pyvrp

    solve = {"ortools": solve_ortools, "pyvrp": solve_pyvrp}[name]
    return lambda problem: solve(problem, problem_limit_s)


@pytest.mark.skipif(not _BASELINES, reason="neither ortools nor pyvrp is installed")
@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_draws())
def test_every_baseline_plan_is_feasible_from_scratch(d: _Draw) -> None:
    """OR-Tools and PyVRP (where installed): their plans pass the same from-scratch check."""
    made = _built(d)
    if made is None:
        return
    scenario, built = made
    from gcs.planning import outcome

    for name in _BASELINES:
        route = _baseline(name, 0.1)(built.problem)
        out = outcome(built.problem, route, solver=name, mods="vanilla", order="free", seed=0,
                      runtime_s=0.0)
        if out.feasible:
            assert _recheck(scenario, built, out) == [], (name, out.waypoints)


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_draws())
def test_every_solver_plan_is_feasible_from_scratch_long(d: _Draw) -> None:
    """The long variant: many more random scenarios, Table 1's GA."""
    made = _built(d)
    if made is None:
        return
    scenario, built = made
    for solver, order in _RUNS:
        # pyvrp+ls runs to its deadline: the short variant's, or 150 examples outlast the timeout
        out = plan(built.problem, solver=solver, mods=d.mods, order=order, seed=0,
                   deadline_s=10.0 if solver == "exact" else _DEADLINE_S.get(solver))
        if out.feasible:
            assert _recheck(scenario, built, out) == [], (solver, order, out.waypoints)


_FIXED = _Draw(buildings=[(4, 0.0, 0.0, 40.0, 40.0, 60.0), (1, 5.0, -5.0, 30.0, 20.0, 50.0)],
               points=[(20.0, 150.0), (280.0, 150.0), (150.0, 280.0), (150.0, 20.0),
                       (250.0, 250.0), (60.0, 260.0), (150.0, 200.0)],
               n_originals=4, next_index=1, share=0.8, extra=(0.3, 0.0, 0.0), mods="ABCD")


def test_fixed_scenario_gives_plans_that_pass_the_recheck() -> None:
    """On a fixed scenario with buildings across the direct lines, every solver returns a plan
    and each passes the from-scratch check (so the property test is not vacuous)."""
    assert _check_all(_FIXED, _RUNS) == len(_RUNS)


def test_recheck_rejects_a_plan_over_its_limits() -> None:
    """The from-scratch check flags a plan whose recomputed energy exceeds a tightened limit."""
    made = _built(_FIXED)
    assert made is not None
    scenario, built = made
    out = plan(built.problem, solver="greedy", mods="ABCD")
    assert out.feasible and out.waypoints
    tight = replace(built.problem, limits=replace(built.problem.limits,
                                                  energy_wh=0.5 * out.resources_used.energy_wh))
    problems = _recheck(scenario, replace(built, problem=tight), out)
    assert any("over the limits" in msg for msg in problems)


def test_a_free_order_only_solver_refuses_the_trajectory_order() -> None:
    """pyvrp+ls with order "ordered" is a clear error, not a plan in the wrong order."""
    made = _built(_FIXED)
    assert made is not None
    with pytest.raises(ValueError, match="free order only"):
        plan(made[1].problem, solver="pyvrp+ls", order="ordered")


def test_beam_ga_plans_in_the_missions_order_only() -> None:
    """beam+ga with order "free" is a clear error (the beam walks the trajectory order)."""
    made = _built(_FIXED)
    assert made is not None
    with pytest.raises(ValueError, match="beam\\+ga plans in the mission's order only"):
        plan(made[1].problem, solver="beam+ga", order="free")


def test_beam_ga_is_at_least_as_good_as_its_beam() -> None:
    """The GA starts from the beam's plans and keeps the best it has seen."""
    made = _built(_FIXED)
    assert made is not None
    out = plan(made[1].problem, solver="beam+ga", mods="ABCD", params=_SMALL_GA)
    assert out.feasible
    assert out.reward >= out.extra["beam_reward"]


def _beyond_the_cutoff() -> ReplanProblem:
    """Start (0, 0), goal (100, 0) on T; the 3-point alternate 40 m off T, the 1-point one 10 m
    off it; the limit takes one of them, not both."""
    return make_problem([(0, 0), (100, 0), (30, 10), (50, 40)], [0, 0, 1, 3], limit=130.0,
                        dist_to_t=[0.0, 0.0, 10.0, 40.0])


def test_wide_ga_collects_an_alternate_beyond_the_cutoff() -> None:
    """wide+ga's second beam looks past mod A's cutoff: the 3-point alternate 40 m off T."""
    problem = _beyond_the_cutoff()
    out = plan(problem, solver="wide+ga", mods="ABCD", params=replace(_SMALL_GA, cutoff_m=25.0))
    assert out.feasible and out.waypoints == ("n3",) and out.reward == 3.0


def test_beam_ga_keeps_to_the_cutoff() -> None:
    """The default beam+ga plans over the cutoff set only: the 1-point alternate."""
    problem = _beyond_the_cutoff()
    out = plan(problem, solver="beam+ga", mods="ABCD", params=replace(_SMALL_GA, cutoff_m=25.0))
    assert out.feasible and out.waypoints == ("n2",) and out.reward == 1.0


def test_ga_keeps_to_the_cutoff() -> None:
    """The paper's GA with mod A searches the cutoff set only: the 1-point alternate."""
    problem = _beyond_the_cutoff()
    out = plan(problem, solver="ga", mods="ABCD", params=replace(_SMALL_GA, cutoff_m=25.0))
    assert out.feasible and out.waypoints == ("n2",) and out.reward == 1.0
