"""`gcs bench op`: rows per instance, solver and limit; summary; table and JSON from main."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bench.planner.op import run_export_bench, run_op_bench, summarize
from bench.planner.op import main as op_main
from bench.planner.op_instances import DATA_ENV
from gcs.replan.problem import ReplanProblem


@pytest.fixture
def op_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Two tiny instances: point 2 (score 10) fits the budget, point 3 (score 5) does not."""
    (tmp_path / "set").mkdir()
    for name, budget in (("tiny_a", 4.0), ("tiny_b", 2.5)):
        (tmp_path / "set" / f"{name}.txt").write_text(
            f"{budget} 1\n0 0 0\n2 0 0\n1 0 10\n1 5 5\n")
    bks = {"tiny_a": {"bks": 10.0, "proven_optimal": True},
           "tiny_b": {"bks": 10.0, "proven_optimal": True}}
    (tmp_path / "BKS.json").write_text(json.dumps(bks))
    monkeypatch.setenv(DATA_ENV, str(tmp_path))
    return tmp_path


def _take_two(problem: ReplanProblem, time_limit_s: float) -> list[int] | None:
    return [2]


def _direct(problem: ReplanProblem, time_limit_s: float) -> list[int] | None:
    return []


def _cheat(problem: ReplanProblem, time_limit_s: float) -> list[int] | None:
    return [2, 3]  # over the budget: must count as no solution


def test_rows_give_gap_to_bks_and_flag_infeasible_routes(op_dir: Path) -> None:
    """Gap is 0 for the optimum, 100 % for the direct flight and for an infeasible route."""
    rows = run_op_bench({"two": _take_two, "direct": _direct, "cheat": _cheat},
                        time_limits_s=(1.0,))
    by = {(r["instance"], r["solver"]): r for r in rows}
    assert len(rows) == 6
    assert by[("tiny_a", "two")]["gap_pct"] == 0.0
    assert by[("tiny_a", "direct")]["gap_pct"] == 100.0
    assert by[("tiny_a", "cheat")]["feasible"] is False
    assert by[("tiny_a", "cheat")]["gap_pct"] == 100.0


def test_summary_counts_optimal_hits_and_failures(op_dir: Path) -> None:
    """Per solver and limit: optimal hits and no-solution counts over the instances."""
    rows = run_op_bench({"two": _take_two, "cheat": _cheat}, time_limits_s=(1.0, 2.0))
    summary = {(s["solver"], s["time_limit_s"]): s for s in summarize(rows)}
    assert summary[("two", 1.0)]["optimal_hits"] == 2
    assert summary[("cheat", 2.0)]["no_solution"] == 2
    assert summary[("two", 2.0)]["median_gap_pct"] == 0.0


def test_main_writes_json_for_the_chosen_solvers(op_dir: Path, tmp_path: Path) -> None:
    """main() with a registry: a table on screen, rows and summary in OUT/bench_op.json."""
    out = tmp_path / "out"
    code = op_main(["--solvers", "two", "--time-limits", "0.5", "--out", str(out)],
                   solvers={"two": _take_two, "direct": _direct})
    assert code == 0
    doc = json.loads((out / "bench_op.json").read_text())
    assert {r["solver"] for r in doc["rows"]} == {"two"}
    assert doc["summary"][0]["optimal_hits"] == 2


def test_main_rejects_unknown_solver(op_dir: Path) -> None:
    """An unknown solver name is a usage error (exit 2)."""
    with pytest.raises(SystemExit) as exc:
        op_main(["--solvers", "nope"], solvers={"two": _take_two})
    assert exc.value.code == 2


@pytest.fixture
def export(tmp_path: Path) -> Path:
    """A tiny export: n2 (reward 10) fits the 4 m limit, n3 (reward 5, 5 m off the line) does not."""
    from tests.gcs.replan.conftest import make_problem

    path = tmp_path / "tiny_export.json"
    make_problem([(0, 0), (2, 0), (1, 0), (1, 5)], [0, 0, 10, 5], limit=4.0).save(path)
    return path


def test_exports_are_scored_against_the_exact_reference(export: Path) -> None:
    """On an export the exact free-order result is the reference; an over-limit route is
    reported as infeasible, a missing one as no solution."""
    rows, refs = run_export_bench({"two": _take_two, "cheat": _cheat, "none": lambda p, t: None},
                                  [export], (1.0,), reference_limit_s=5.0)
    assert refs[0]["reference"] == 10.0 and refs[0]["proven_optimal"] is True
    by = {r["solver"]: r for r in rows}
    assert by["two"]["gap_pct"] == 0.0 and by["two"]["status"] == "ok"
    assert by["cheat"]["status"] == "infeasible" and by["cheat"]["gap_pct"] == 100.0
    assert by["none"]["status"] == "no_solution"


def test_main_on_exports_writes_their_json(export: Path, tmp_path: Path) -> None:
    """main() --problem FILE: rows, references and summary in OUT/bench_op_exports.json."""
    out = tmp_path / "out"
    code = op_main(["--solvers", "two", "--time-limits", "0.5", "--problem", str(export),
                    "--reference-limit", "5", "--out", str(out)], solvers={"two": _take_two})
    assert code == 0
    doc = json.loads((out / "bench_op_exports.json").read_text())
    assert doc["references"][0]["instance"] == "tiny_export"
    assert doc["summary"][0]["optimal_hits"] == 1
