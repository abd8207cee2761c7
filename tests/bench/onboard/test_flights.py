"""The onboard benchmark's driver: a small run gives the summary JSON, the same twice."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from bench.onboard import flights
from bench.onboard.flights import run, run_bench


@pytest.mark.slow
def test_a_small_run_writes_the_issue_summary(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    """One flight per fault type and one fault-free: every type flown, the JSON printed and
    written alike."""
    out = tmp_path / "bench.json"
    assert run(argparse.Namespace(seeds=1, fault_free=1, json=out)) == 0
    printed = json.loads(capsys.readouterr().out)
    assert json.loads(out.read_text()) == printed
    assert {k: v["runs"] for k, v in printed["faults"].items()} == {
        "cell_loss": 1, "parasitic_load": 1, "speed_loss": 1}
    assert printed["fault_free"]["flights"] == 1
    assert printed["cycle_ms_median"] > 0


def test_json_alone_prints_the_summary_as_one_line(monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """`onboard bench --json`: one JSON object on stdout, as every command's --json."""
    monkeypatch.setattr(flights, "run_bench", lambda **kw: {"faults": {}, "kw": kw})
    assert run(argparse.Namespace(seeds=1, fault_free=0, json="-")) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and json.loads(out)["kw"] == {"seeds": 1, "fault_free": 0}


def test_bad_sizes_exit_2() -> None:
    """No flights per fault type is refused before anything is flown."""
    assert run(argparse.Namespace(seeds=0, fault_free=1, json=None)) == 2


@pytest.mark.slow
def test_same_seeds_same_outcomes() -> None:
    """The flights are seeded: two runs agree on everything but the timing."""
    a = run_bench(seeds=1, fault_free=0, log=False)
    b = run_bench(seeds=1, fault_free=0, log=False)
    a.pop("cycle_ms_median"), b.pop("cycle_ms_median")
    assert a == b
