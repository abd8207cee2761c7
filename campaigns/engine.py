"""Run many flights: a local process pool by default, or the same tasks on a Dask cluster.

Dask distributed (not Ray): pip-only and light, a test can start a LocalCluster on 127.0.0.1
itself, and ``Client(address)`` is all it takes to use a real cluster. Every task carries its
own seed and settings, so where it runs never changes what it returns.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field

from campaigns.cosim import CosimSettings, FlightResult, fly
from campaigns.draws import draw
from campaigns.policies import CampaignPolicy

Progress = Callable[[int, int], None]  # (done, total)
LOCAL = "local"


@dataclass(frozen=True, slots=True, kw_only=True)
class Task:
    seed: int
    policy: CampaignPolicy
    settings: CosimSettings = field(default_factory=CosimSettings)


def run_task(task: Task) -> FlightResult:
    return fly(draw(task.seed), task.policy, task.settings)


def paired_tasks(seeds: Sequence[int], policies: Sequence[CampaignPolicy | str],
                 settings: CosimSettings | None = None) -> list[Task]:
    """Every draw under every policy: the pairs share the draw and every random stream."""
    s = settings or CosimSettings()
    return [Task(seed=seed, policy=CampaignPolicy(p), settings=s)
            for seed in seeds for p in policies]


def run_tasks(tasks: Sequence[Task], *, workers: int | None = None, cluster: str | None = None,
              progress: Progress | None = None) -> list[FlightResult]:
    """Results in the order of ``tasks``. ``cluster``: a scheduler address, or ``local``."""
    if cluster is not None:
        return _run_dask(tasks, cluster, workers, progress)
    workers = workers or os.cpu_count() or 1
    if workers == 1:
        out = []
        for k, t in enumerate(tasks):
            out.append(run_task(t))
            if progress:
                progress(k + 1, len(tasks))
        return out
    results: list[FlightResult | None] = [None] * len(tasks)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(run_task, t): k for k, t in enumerate(tasks)}
        for done, fut in enumerate(as_completed(futures), start=1):
            results[futures[fut]] = fut.result()
            if progress:
                progress(done, len(tasks))
    return [r for r in results if r is not None]


def _run_dask(tasks: Sequence[Task], address: str, workers: int | None,
              progress: Progress | None) -> list[FlightResult]:
    from dask.distributed import Client, LocalCluster
    from dask.distributed import as_completed as dask_completed

    cluster = None
    if address == LOCAL:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, host="127.0.0.1", dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(address)
    try:
        futures = client.map(run_task, list(tasks), pure=False)
        index = {f.key: k for k, f in enumerate(futures)}
        results: list[FlightResult | None] = [None] * len(tasks)
        for done, fut in enumerate(dask_completed(futures), start=1):
            results[index[fut.key]] = fut.result()
            if progress:
                progress(done, len(tasks))
        return [r for r in results if r is not None]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
