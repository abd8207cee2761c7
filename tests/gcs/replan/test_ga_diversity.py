from __future__ import annotations

import numpy as np

from gcs.replan.ga.diversity import similarity


def test_identical_population_has_similarity_one() -> None:
    """A population of copies is as poor in diversity as it gets."""
    assert similarity(np.ones((50, 70), dtype=bool)) == 1.0


def test_distinct_population_has_similarity_zero() -> None:
    """A population without duplicates scores 0, also for masks wider than 64 columns."""
    masks = np.eye(70, dtype=bool)
    assert similarity(masks) == 0.0
    assert similarity(masks[:, :20][:20]) == 0.0


def test_similarity_is_the_share_of_duplicates() -> None:
    """Ten members with five distinct masks: (10 - 5) / (10 - 1)."""
    masks = np.repeat(np.eye(5, dtype=bool), 2, axis=0)
    assert similarity(masks) == 5 / 9
