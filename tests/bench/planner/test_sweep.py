"""The GA sweep's bookkeeping (a tiny sweep; the real one is `gcs bench sweep`)."""

from __future__ import annotations

from bench.planner.sweep import best_under, sweep


def test_best_under_keeps_only_fast_settings_best_first() -> None:
    """Rows under the time limit, sorted by mean reward (then time); slower ones dropped."""
    result = {"cells": [
        {"population": 100, "generations": 25, "mean_time_s": 0.5, "mean_reward": 40.0},
        {"population": 500, "generations": 100, "mean_time_s": 3.0, "mean_reward": 44.0},
        {"population": 2000, "generations": 200, "mean_time_s": 9.0, "mean_reward": 45.0},
        {"population": 250, "generations": 200, "mean_time_s": 1.5, "mean_reward": 44.0},
    ]}
    rows = best_under(result, time_limit_s=5.0)
    assert [(r["population"], r["generations"]) for r in rows] == [(250, 200), (500, 100),
                                                                  (100, 25)]


def test_sweep_grid_has_one_cell_per_setting_and_rewards_below_optimum() -> None:
    """Two settings, one repeat: two cells, each at or under the proven optimum."""
    result = sweep("default", repeats=1, populations=(50,), generations=(5, 10))
    assert [(c["population"], c["generations"]) for c in result["cells"]] == [(50, 5), (50, 10)]
    assert all(c["mean_reward"] <= result["optimum"] for c in result["cells"])
