"""The engine: the same tasks give the same results on the process pool and on Dask."""

from __future__ import annotations

import pytest

from campaigns.cosim import FlightResult
from campaigns.engine import jobs_of, paired_tasks, run_tasks
from campaigns.results import flight_row

WALL_CLOCK = ("physics_s", "estimation_s", "planning_s", "other_s")


def _rows(results: list[FlightResult]) -> list[dict[str, object]]:
    # Compared as CSV rows: NaN fields read "" there, and NaN never equals itself.
    return [{k: v for k, v in flight_row(r).items() if k not in WALL_CLOCK} for r in results]


@pytest.mark.slow  # over 10 s: make test-all runs it
def test_pool_and_local_dask_cluster_agree() -> None:
    """Four flights (two draws, replan and rtl) on 2 processes and on a 2-worker LocalCluster."""
    tasks = paired_tasks([1, 3], ["replan", "rtl"])
    pool = run_tasks(tasks, workers=2)
    dask = run_tasks(tasks, workers=2, cluster="local")
    assert [(r.draw.seed, r.policy) for r in pool] == [(t.seed, t.policy) for t in tasks]
    assert _rows(pool) == _rows(dask)


def test_jobs_group_the_tasks_of_one_draw() -> None:
    """One job per seed, in first-appearance order, holding that seed's task indices."""
    tasks = paired_tasks([5, 7], ["replan", "rtl"]) + paired_tasks([5], ["none"])
    assert jobs_of(tasks) == [[0, 1, 4], [2, 3]]
