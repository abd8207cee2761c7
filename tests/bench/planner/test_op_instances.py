"""Reading the classic OP instances and BKS.json, and the exact solver against BKS."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gcs.replan.exact import solve_exact
from bench.planner.op_instances import (
    DATA_ENV, OpFormatError, data_dir, instance_paths, load_bks, read_instance,
)

needs_data = pytest.mark.skipif(
    data_dir() is None or not data_dir().is_dir(),  # type: ignore[union-attr]
    reason=f"classic OP data not found at {data_dir()} (set {DATA_ENV})")


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "tiny.txt"
    path.write_text(text)
    return path


def test_reads_budget_points_and_euclidean_distances(tmp_path: Path) -> None:
    """Line 1 is the budget; start and end come first; distances are unrounded Euclidean."""
    problem = read_instance(_write(tmp_path, "7.5\t1\n0 0 0\n3 4 0\n1 1 10\n2 0 5\n"))
    assert (problem.start, problem.goal) == (0, 1)
    assert problem.candidates.tolist() == [2, 3]
    assert problem.rewards.tolist() == [0, 0, 10, 5]
    assert problem.distance_m[0, 1] == 5.0 and problem.distance_m[0, 2] == pytest.approx(2**0.5)
    assert np.array_equal(problem.time_s, problem.distance_m)
    assert problem.limits.distance_m == problem.limits.energy_wh == 7.5
    assert problem.max_originals is None


@pytest.mark.parametrize(
    ("text", "where"),
    [
        ("5 1\n0 0 0\n1 x 0\n", ":3:"),
        ("5 1\n0 0 0\n1 1\n", ":3:"),
        ("5\n0 0 0\n1 1 0\n", ":1:"),
        ("5 2\n0 0 0\n1 1 0\n", ":1:"),
        ("", ":1:"),
        ("5 1\n0 0 0\n", ":2:"),
    ],
)
def test_malformed_file_names_file_and_line(tmp_path: Path, text: str, where: str) -> None:
    """Bad numbers, wrong columns, P != 1, empty files: the error names file and line."""
    path = _write(tmp_path, text)
    with pytest.raises(OpFormatError, match=rf"tiny\.txt{where}"):
        read_instance(path)


def test_data_dir_follows_the_environment(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """UAV_REPLAN_OP_DATA overrides the default data folder."""
    monkeypatch.setenv(DATA_ENV, str(tmp_path))
    assert data_dir() == tmp_path


def test_malformed_bks_names_file(tmp_path: Path) -> None:
    """A BKS entry without 'bks' is reported with the file and the entry name."""
    path = tmp_path / "BKS.json"
    path.write_text('{"x": {"best": 1}}')
    with pytest.raises(OpFormatError, match=r"BKS\.json.*'x'"):
        load_bks(path)


@needs_data
def test_bks_covers_every_instance_file() -> None:
    """BKS.json has one entry per instance file (49), all proven optimal."""
    bks = load_bks()
    names = [p.stem for p in instance_paths()]
    assert len(names) == 49 and set(names) == set(bks)
    assert all(b.proven_optimal for b in bks.values())


def _instances() -> list[Path]:
    root = data_dir()
    return instance_paths() if root is not None and root.is_dir() else []


# Every eighth instance, across all three sets, runs in `make test`; all 49 run in
# `make test-all` (about 4 minutes on the 2-core machine) and in `gcs bench op`.
# Two of that sample take the MILP about 25 s each; they run with the rest in `make test-all`.
_HARD = {"tsiligirides_problem_3_budget_030", "tsiligirides_problem_3_budget_070"}
_SAMPLE = {p.stem for p in _instances()[::8]} - _HARD


@needs_data
@pytest.mark.parametrize("path", [p for p in _instances() if p.stem in _SAMPLE],
                         ids=lambda p: p.stem)
def test_exact_matches_bks_on_a_sample(path: Path) -> None:
    """Free order, a sample of the sets: the MILP proves the best known solution optimal."""
    _check_bks(path)


def _check_bks(path: Path) -> None:
    problem = read_instance(path)
    result = solve_exact(problem, order="free", time_limit_s=90)
    assert result.optimal
    assert result.reward == pytest.approx(load_bks()[path.stem].reward)
    assert result.route is not None and problem.check_route(result.route, ordered=False) == []


@needs_data
@pytest.mark.slow
@pytest.mark.parametrize("path", _instances(), ids=lambda p: p.stem)
def test_exact_matches_bks(path: Path) -> None:
    """Free order, all 49: the MILP proves the best known solution optimal, with a route."""
    _check_bks(path)
