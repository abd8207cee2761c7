"""The ablation benchmark's bookkeeping (small runs; the real numbers come from `gcs bench`)."""

from __future__ import annotations

import pytest

from bench.planner.ablation import markdown, parse_budget, run_ablation


def test_trials_never_beat_the_proven_optimum_of_their_node_set() -> None:
    """Every trial's rewards lie at or below the optimum over the same nodes; gaps are >= 0."""
    result = run_ablation("default", runs=2, trials=("vanilla", "ABCD"))
    rows = result["trials"]
    assert [r["mods"] for r in rows] == ["vanilla", "ABCD"]
    for r in rows:
        assert r["mean_reward"] <= r["optimum"] + 1e-9
        assert r["mean_gap"] >= -1e-12
    assert rows[1]["optimum"] == result["optimum_cutoff"]
    assert "| 2 | ABCD |" in markdown(result)


def test_each_budget_gets_its_own_rows_in_one_run() -> None:
    """Two budgets give one row per (budget, trial), each labelled with its population x gens."""
    result = run_ablation("default", runs=1, trials=("ABCD",), budgets=((40, 3), (60, 2)))
    assert [(r["population"], r["generations"]) for r in result["trials"]] == [(40, 3), (60, 2)]
    assert "| 1 | ABCD | 40x3 |" in markdown(result)


def test_budget_text_is_population_x_generations() -> None:
    """'100x25' parses to (100, 25); anything else is a ValueError naming the text."""
    assert parse_budget("100x25") == (100, 25)
    with pytest.raises(ValueError, match="abc"):
        parse_budget("abc")
