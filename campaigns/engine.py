"""Run many flights: a local process pool by default, or the same tasks on a Dask cluster.

Dask distributed (not Ray): pip-only and light, a test can start a LocalCluster on 127.0.0.1
itself, and ``Client(address)`` is all it takes to use a real cluster. Every task carries its
own seed and settings, so where it runs never changes what it returns.

Tasks go to the workers one draw at a time: the flights of a draw under the agent's policies
share their flight up to the agent's first action (``cosim.fly_all``), and one job per draw
also pickles one draw's results, not one flight's.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field

from campaigns.cosim import CosimSettings, FlightResult, fly, fly_all
from campaigns.draws import Draw, base_scenario, draw
from campaigns.policies import CampaignPolicy
from gcs.procs import pool_kwargs

Progress = Callable[[int, int], None]  # (done, total)
LOCAL = "local"


@dataclass(frozen=True, slots=True, kw_only=True)
class Task:
    seed: int
    policy: CampaignPolicy
    settings: CosimSettings = field(default_factory=CosimSettings)


def _draw(seed: int, settings: CosimSettings) -> Draw:
    """The draw of ``seed`` over the loops of the campaign's base environment."""
    loops = tuple(sorted(base_scenario(settings.base_scenario).environment.trajectories))
    return draw(seed, trajectories=loops)


def run_task(task: Task) -> FlightResult:
    return fly(_draw(task.seed, task.settings), task.policy, task.settings)


def run_job(tasks: Sequence[Task]) -> list[FlightResult]:
    """The tasks of one draw (one seed), flown together; results in the order given."""
    seeds = {t.seed for t in tasks}
    if len(seeds) != 1:
        raise ValueError(f"a job flies one draw, got seeds {sorted(seeds)}")
    return fly_all(_draw(tasks[0].seed, tasks[0].settings),
                   [(t.policy, t.settings) for t in tasks])


def jobs_of(tasks: Sequence[Task]) -> list[list[int]]:
    """Indices of ``tasks`` grouped by seed, in the order each seed first appears."""
    by_seed: dict[int, list[int]] = {}
    for k, t in enumerate(tasks):
        by_seed.setdefault(t.seed, []).append(k)
    return list(by_seed.values())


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
    jobs = jobs_of(tasks)
    results: list[FlightResult | None] = [None] * len(tasks)
    done = 0

    def collect(job: list[int], out: list[FlightResult]) -> None:
        nonlocal done
        for k, r in zip(job, out, strict=True):
            results[k] = r
        done += len(job)
        if progress:
            progress(done, len(tasks))

    if workers == 1:
        for job in jobs:
            collect(job, run_job([tasks[k] for k in job]))
    else:
        pool = ProcessPoolExecutor(max_workers=workers, **pool_kwargs())
        try:
            futures = {pool.submit(run_job, [tasks[k] for k in job]): job for job in jobs}
            for fut in as_completed(futures):
                collect(futures[fut], fut.result())
        except BaseException:
            # Ctrl-C or a failed draw: the queued draws are dropped, not flown first (a
            # context manager's shutdown would wait for every one of them).
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown()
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
        jobs = jobs_of(tasks)
        futures = client.map(run_job, [[tasks[k] for k in job] for job in jobs], pure=False)
        index = {f.key: job for f, job in zip(futures, jobs, strict=True)}
        results: list[FlightResult | None] = [None] * len(tasks)
        done = 0
        for fut in dask_completed(futures):
            job = index[fut.key]
            for k, r in zip(job, fut.result(), strict=True):
                results[k] = r
            done += len(job)
            if progress:
                progress(done, len(tasks))
        return [r for r in results if r is not None]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
