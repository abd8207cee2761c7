"""`gcs`: --json alone or with a file, errors on stderr, one list of solver names, and which
modules a command loads."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import pytest

from gcs import planning
from gcs.cli import build_parser, main
from gcs.cli.serve_commands import config_from
from gcs.solvers import FREE_SOLVERS, PLAN_SOLVERS, SOLVERS
from missions.cli_common import walk_parsers

ROOT = Path(__file__).resolve().parents[3]
FAST = ["plan", "--deadline", "0.3"]  # the default scenario, a short GA search


def _option(prog: str, dest: str) -> argparse.Action:
    parser = next(p for p in walk_parsers(build_parser()) if p.prog == prog)
    return next(a for a in parser._actions if a.dest == dest)


def test_plan_json_alone_prints_one_object_and_nothing_else(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*FAST, "--json"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    doc = json.loads(out)
    assert doc["scenario"] == "default" and doc["feasible"] is True


def test_plan_json_file_writes_the_object_and_keeps_the_report_on_stdout(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "plan.json"
    assert main([*FAST, "--json", str(path)]) == 0
    assert json.loads(path.read_text())["scenario"] == "default"
    assert "kept" in capsys.readouterr().out  # the table


def test_free_order_plans_with_the_free_order_planner_by_default(
        capsys: pytest.CaptureFixture[str]) -> None:
    """`gcs plan --order free` without --solver uses pyvrp+ls, and the plan is feasible."""
    assert main([*FAST, "--order", "free", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["solver"] == "pyvrp+ls" and doc["order"] == "free" and doc["feasible"] is True


def test_a_bad_value_with_json_is_an_error_line_on_stderr(
        capsys: pytest.CaptureFixture[str]) -> None:
    """--json changes the data's form, not the errors': `prog: error: ...` on stderr, exit 2."""
    assert main(["plan", "--json", "--deadline", "-1"]) == 2
    printed = capsys.readouterr()
    assert printed.out == ""
    assert printed.err.splitlines()[-1] == "gcs plan: error: --deadline must be positive, got -1.0"


def test_a_bad_argument_prints_usage_then_the_error_line(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "--json", "--solver", "magic"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: gcs plan ")
    assert err.splitlines()[-1].startswith("gcs plan: error: argument --solver: invalid choice")


def test_a_malformed_scenario_names_the_command(capsys: pytest.CaptureFixture[str],
                                                tmp_path: Path) -> None:
    assert main(["plan", "--scenario", str(tmp_path / "none.yaml")]) == 2
    assert capsys.readouterr().err.startswith("gcs plan: error: ")


def test_plan_serve_and_campaign_offer_the_one_solver_list() -> None:
    """gcs serve --solver and gcs campaign --planner: gcs.solvers.SOLVERS (the daemon's); gcs plan
    --solver: those and the free-order ones, PLAN_SOLVERS."""
    assert planning.SOLVERS is SOLVERS
    for prog, dest in (("gcs serve", "solver"), ("gcs campaign", "planner")):
        assert tuple(_option(prog, dest).choices) == SOLVERS, prog  # type: ignore[arg-type]
    assert tuple(_option("gcs plan", "solver").choices) == PLAN_SOLVERS  # type: ignore[arg-type]
    assert PLAN_SOLVERS == SOLVERS + FREE_SOLVERS


@pytest.mark.parametrize("solver", SOLVERS)
def test_serve_accepts_every_solver(solver: str) -> None:
    """`gcs serve --solver ga+ls` (and every other) reaches the daemon's config."""
    args = build_parser().parse_args(["serve", "--solver", solver])
    assert config_from(args).solver == solver


def test_plan_does_not_load_the_other_subcommands() -> None:
    """``gcs plan`` skips the daemon, bench and campaign modules (seconds of imports)."""
    code = ("import sys; from gcs.cli import build_parser; "
            "build_parser(['plan']).parse_args(['plan', '--solver', 'greedy']); "
            "print(sorted(m for m in ('gcs.cli.serve_commands', 'gcs.cli.bench', 'campaigns.cli') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=60, check=True)
    assert out.stdout.strip() == "[]"


def test_without_a_command_every_subcommand_is_registered() -> None:
    help_text = build_parser([]).format_help()
    assert all(name in help_text for name in ("plan", "serve", "upload", "start", "bench", "demo",
                                              "campaign"))
