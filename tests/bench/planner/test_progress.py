"""Benchmarks that run in a worker process still show their progress on stderr."""

from __future__ import annotations

import io

from rich.console import Console

from bench.planner import commands


def _three_steps(value: int) -> int:
    for _ in range(3):
        commands._tick()
    return value * 2


def test_a_worker_job_returns_its_result() -> None:
    err = Console(file=io.StringIO())
    assert commands._in_worker(err, "job", 3, _three_steps, 21) == 42


def test_each_tick_of_the_worker_advances_the_bar_to_the_end() -> None:
    out = io.StringIO()
    err = Console(file=out, force_terminal=True, width=100)
    commands._in_worker(err, "job", 3, _three_steps, 1)
    assert "100%" in out.getvalue()
