from __future__ import annotations

import numpy as np

from gcs.replan.ga.evaluate import Space, evaluate, make_space, route_totals
from gcs.replan.ga.operators import (
    MutationOp,
    crossover,
    insertion_fits,
    mutate,
    select_parents,
)
from gcs.replan.problem import ReplanProblem
from tests.gcs.replan.conftest import make_problem

# Four waypoints on the segment start (0,0) -> goal (10,0): any subset costs 10 m.
_LINE = [(0, 0), (10, 0), (2, 0), (4, 0), (6, 0), (8, 0)]


def _line_space(limit: float = 100.0) -> Space:
    return make_space(make_problem(_LINE, [0, 0, 1, 1, 1, 1], limit=limit))


def _forced(op: MutationOp, rows: int) -> np.ndarray:
    return np.full(rows, int(op))


def test_mutation_add_adds_one_unselected_waypoint(rng: np.random.Generator) -> None:
    """Add selects exactly one more waypoint and keeps the others."""
    space = _line_space()
    masks = np.array([[True, False, False, True]] * 50)
    out, _ = mutate(space, masks, 1.0, rng, ops=_forced(MutationOp.ADD, 50))
    assert (out.sum(axis=1) == 3).all() and (out[:, [0, 3]]).all()


def test_mutation_subtract_removes_one_selected_waypoint(rng: np.random.Generator) -> None:
    """Subtract drops exactly one of the selected waypoints."""
    space = _line_space()
    masks = np.array([[True, False, True, True]] * 50)
    out, _ = mutate(space, masks, 1.0, rng, ops=_forced(MutationOp.SUBTRACT, 50))
    assert (out.sum(axis=1) == 2).all() and not out[:, 1].any()


def test_mutation_replace_swaps_one_waypoint(rng: np.random.Generator) -> None:
    """Replace keeps the count and changes exactly one selected and one unselected waypoint."""
    space = _line_space()
    masks = np.array([[True, False, True, False]] * 50)
    out, _ = mutate(space, masks, 1.0, rng, ops=_forced(MutationOp.REPLACE, 50))
    assert (out.sum(axis=1) == 2).all()
    assert ((out != masks).sum(axis=1) == 2).all()


def test_mutation_over_limits_returns_the_original(rng: np.random.Generator) -> None:
    """An addition that breaks the limits is rejected and the candidate comes back unchanged."""
    # Off-line waypoint at (5, 30): any route through it exceeds the 20 m limit.
    p = make_problem([(0, 0), (10, 0), (5, 0), (5, 30)], [0, 0, 5, 1], limit=20.0)
    masks = np.array([[True, False]] * 20)
    out, _ = mutate(make_space(p), masks, 1.0, rng, ops=_forced(MutationOp.ADD, 20))
    assert (out == masks).all()


def test_mutation_rate_zero_changes_nothing(synthetic_problem: ReplanProblem,
                                            rng: np.random.Generator) -> None:
    """With mutation rate 0 every candidate is returned unaltered."""
    space = make_space(synthetic_problem)
    masks = rng.random((30, space.m)) < 0.1
    out, _ = mutate(space, masks, 0.0, rng)
    assert (out == masks).all()


def test_crossover_child_is_head_of_a_and_tail_of_b(rng: np.random.Generator) -> None:
    """One-point crossover: the child's columns before the cut come from a, the rest from b."""
    space = _line_space()
    a = np.array([[True, True, False, False]] * 40)
    b = np.array([[False, False, True, True]] * 40)
    children, _ = crossover(space, a, b, 1.0, rng)
    expected = {(True, False, True, True), (True, True, True, True), (True, True, False, True)}
    seen = {tuple(bool(v) for v in child) for child in children}
    assert seen == expected


def test_infeasible_crossover_child_is_replaced_by_parent_a(rng: np.random.Generator) -> None:
    """A child over the limits is rejected in favour of a copy of parent a."""
    # a alone, via (5, 30), costs 2 x 30.41 = 60.8 m; b, via (5, 0), 10 m; the only child (cut 1)
    # visits both: 30.41 + 30 + 5 = 65.4 m, over the 62 m limit.
    p = make_problem([(0, 0), (10, 0), (5, 30), (5, 0)], [0, 0, 5, 1], limit=62.0)
    a = np.array([[True, False]] * 30)
    b = np.array([[False, True]] * 30)
    children, _ = crossover(make_space(p), a, b, 1.0, rng)
    assert evaluate(make_space(p), children).feasible.all()
    assert (children == a).all()


def test_selection_never_picks_zero_fitness(rng: np.random.Generator) -> None:
    """Parents are drawn in proportion to fitness: a zero-fitness candidate is never chosen."""
    fitness = np.array([0.0, 3.0, 1.0, 0.0])
    picks = select_parents(fitness, 2000, rng)
    assert set(np.unique(picks)) == {1, 2}
    assert 2.5 < (picks == 1).sum() / (picks == 2).sum() < 3.5


def test_offspring_evaluation_matches_a_fresh_one(synthetic_problem: ReplanProblem,
                                                  rng: np.random.Generator) -> None:
    """The evaluation carried through crossover and mutation equals evaluating the result anew."""
    space = make_space(synthetic_problem)
    a = rng.random((80, space.m)) < 0.12
    b = rng.random((80, space.m)) < 0.12
    children, ev = crossover(space, a, b, 0.8, rng)
    children, ev = mutate(space, children, 0.5, rng, ev=ev)
    fresh = evaluate(space, children)
    for name in ("resources", "reward", "feasible", "fitness", "utilisation"):
        np.testing.assert_array_equal(getattr(ev, name), getattr(fresh, name))


def test_mutation_add_draws_only_among_waypoints_that_fit(rng: np.random.Generator) -> None:
    """Add picks uniformly among the unselected waypoints whose insertion fits, so it never
    wastes the mutation on one that line 12 would reject while another one fits."""
    # Columns: (5, 0) on the line and three off-line ones at (5, 30): only (5, 0) fits 20 m.
    p = make_problem([(0, 0), (10, 0), (5, 30), (5, 0), (5, 31), (5, 32)], [0, 0, 1, 1, 1, 1],
                     limit=20.0)
    space = make_space(p)
    masks = np.zeros((40, space.m), dtype=bool)
    out, _ = mutate(space, masks, 1.0, rng, ops=_forced(MutationOp.ADD, 40))
    on_line = int(np.flatnonzero(space.nodes == 3)[0])
    assert (out.sum(axis=1) == 1).all() and out[:, on_line].all()


def test_insertion_fits_agrees_with_a_full_evaluation(synthetic_problem: ReplanProblem,
                                                      rng: np.random.Generator) -> None:
    """The insertion table's verdict for every (row, column) equals evaluating the grown route."""
    space = make_space(synthetic_problem)
    masks = rng.random((25, space.m)) < 0.15
    masks = masks[evaluate(space, masks).feasible]
    totals = route_totals(space, masks)
    fits = insertion_fits(space, masks, totals.resources, totals.kept_originals)
    for j in range(space.m):
        grown = masks.copy()
        grown[:, j] = True
        expected = ~masks[:, j] & evaluate(space, grown).feasible
        np.testing.assert_array_equal(fits[:, j], expected)
