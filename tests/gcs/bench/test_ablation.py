"""The ablation benchmark's bookkeeping (small runs; the real numbers come from `gcs bench`)."""

from __future__ import annotations

from gcs.bench.ablation import markdown, run_ablation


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
