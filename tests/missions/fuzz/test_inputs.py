"""Malformed input never crashes or hangs the tools: missions validate/convert, gcs plan and
onboard run --check, on the committed corpus, seeded mutations of every field of the shipped
inputs, oversized and special files, and a handful of real processes."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from tests.missions.fuzz.harness import (
    TOOLS, Run, Tool, run_inprocess, run_subprocess, tools_for,
)
from tests.missions.fuzz.mutate import CORPUS, SCENARIO, FuzzInput, corpus, fields, generate, seeds

pytestmark = pytest.mark.timeout(300)
SEED = 20_250_601
# Mutations drawn per field (one keeps the run near a minute on two shared cores; the agent's
# config is cheap); bench/bench_inputs.py draws all of them.
PER_FIELD = {"scenario": 1, "environment": 1, "plan": 1, "geojson": 1, "mission_yaml": 1,
             "agent": 3}


def _tool(name: str) -> Tool:
    return next(t for t in TOOLS if t.name == name)


def _failures(runs: list[Run]) -> list[str]:
    return [f"{r.input} | {r.tool}: {r.verdict} ({r.detail})" for r in runs
            if r.verdict in ("crash", "hang")]


@pytest.mark.parametrize("item", corpus(), ids=lambda i: i.name.removeprefix("corpus:"))
def test_corpus_input_is_refused_by_every_tool(item: FuzzInput, tmp_path: Path) -> None:
    """Each committed input (one per failure seen before the bounds) is a clean refusal."""
    runs = [run_inprocess(t, item, tmp_path / str(k)) for k, t in enumerate(tools_for(item.kind))]
    assert runs and all(r.verdict == "refused" for r in runs), [r.to_json() for r in runs]


@pytest.mark.parametrize("name", [s.name for s in seeds()])
def test_mutations_of_every_field_never_crash_or_hang(name: str, tmp_path: Path) -> None:
    """Hostile values (huge, deep, non-finite, wrong-typed, missing) in every field, seeded."""
    items = list(generate(seed=SEED, per_field=PER_FIELD[name], names=(name,)))
    seed = next(s for s in seeds() if s.name == name)
    assert len(items) >= len(fields(seed))
    runs = [run_inprocess(t, item, tmp_path / f"{k}-{j}")
            for k, item in enumerate(items) for j, t in enumerate(tools_for(item.kind))]
    assert not _failures(runs)


def _sparse(path: Path, size: int) -> Path:
    with path.open("wb") as fh:
        fh.truncate(size)
    return path


def test_a_17_mib_mission_file_is_refused_at_once(tmp_path: Path) -> None:
    item = FuzzInput(name="17MiB.plan", kind="mission",
                     source=_sparse(tmp_path / "big.plan", 17 * 1024 * 1024))
    runs = [run_inprocess(t, item, tmp_path / str(k)) for k, t in enumerate(tools_for("mission"))]
    assert all(r.verdict == "refused" and "16 MiB" in r.detail for r in runs), runs


def test_dev_zero_as_the_agent_config_is_refused() -> None:
    item = FuzzInput(name="/dev/zero", kind="agent", source=Path("/dev/zero"))
    run = run_inprocess(_tool("onboard run --check --config"), item, Path("/tmp"))
    assert run.verdict == "refused" and "not a regular file" in run.detail


def test_a_fifo_as_the_scenario_is_refused_without_blocking(tmp_path: Path) -> None:
    fifo = tmp_path / "scenario.yaml"
    os.mkfifo(fifo)
    item = FuzzInput(name="fifo", kind="scenario", source=fifo)
    runs = [run_inprocess(t, item, tmp_path / str(k)) for k, t in enumerate(tools_for("scenario"))]
    assert all(r.verdict == "refused" and "FIFO" in r.detail for r in runs), runs


# A handful of real processes: the console scripts, their exit codes and stderr, within 10 s.
SUBPROCESS_CASES = [
    ("plan_int5001.plan", "missions validate", None),
    ("mission_deep10000.yaml", "missions convert", None),
    ("scenario_replan_point_1.0e+12.yaml", "gcs plan", ["plan", "--scenario", "{path}"]),
    ("agent_deep10000.yaml", "onboard run --check --config", None),
]


@pytest.mark.parametrize(("name", "tool", "args"), SUBPROCESS_CASES,
                         ids=[f"{t}:{n}" for n, t, _ in SUBPROCESS_CASES])
def test_the_real_tool_refuses_cleanly(name: str, tool: str, args: list[str] | None,
                                       tmp_path: Path) -> None:
    """Exit code 1 or 2 with a message naming the input, no traceback, within 10 s."""
    path = CORPUS / name
    item = FuzzInput(name=name, kind="-", source=path)
    argv = None if args is None else [a.replace("{path}", str(path)) for a in args]
    run = run_subprocess(_tool(tool), item, tmp_path, args=argv)
    assert run.verdict == "refused", run.to_json()
    assert name in run.detail or "(document)" in run.detail


def test_the_real_gcs_plan_accepts_the_shipped_scenario(tmp_path: Path) -> None:
    """The same process path takes good input: the default scenario plans (GA) within 10 s."""
    item = FuzzInput(name="default.yaml", kind="scenario", source=SCENARIO)
    run = run_subprocess(_tool("gcs plan"), item, tmp_path,
                         args=["plan", "--scenario", str(SCENARIO), "--json"])
    assert run.verdict == "accepted" and run.code == 0, run.to_json()
