"""`gcs campaign`: results on stdout (tables, or one JSON object with --json), progress and
notices on stderr."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from campaigns import cli
from gcs.cli import main

DOC = {"summary": [], "paired": [], "failures": [{"policy": "none", "flights": 1, "unsafe": 0}]}


@pytest.fixture
def fake_run(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """The study itself replaced: it reports progress and returns a fixed summary."""
    def run(args: argparse.Namespace, seeds: range, settings: object,
            progress: cli.Progress) -> tuple[dict[str, object], list[Path]]:
        progress(1, 1)
        return DOC, [tmp_path / "summary.json"]
    monkeypatch.setattr(cli, "_run", run)


@pytest.mark.usefixtures("fake_run")
def test_json_alone_puts_only_the_object_on_stdout(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["campaign", "--scenarios", "1", "--json"]) == 0
    printed = capsys.readouterr()
    assert json.loads(printed.out) == DOC and printed.out.count("\n") == 1
    assert "wrote" in printed.err and "campaign run" in printed.err  # notice and progress bar


@pytest.mark.usefixtures("fake_run")
def test_json_file_gets_the_object_and_stdout_the_tables(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "doc.json"
    assert main(["campaign", "--scenarios", "1", "--json", str(path)]) == 0
    assert json.loads(path.read_text()) == DOC
    out = capsys.readouterr().out
    assert "did not get home safely" in out and "wrote" not in out and "{" not in out


def test_a_bad_count_is_an_error_line_on_stderr(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["campaign", "--scenarios", "0", "--json"]) == 2
    printed = capsys.readouterr()
    assert printed.out == ""
    assert printed.err.strip() == "gcs campaign: error: --scenarios must be >= 1, got 0"


def test_json_before_the_study_is_refused_not_taken_as_a_file(
        capsys: pytest.CaptureFixture[str]) -> None:
    """`gcs campaign --json risk` would write a file named risk and run the default study."""
    assert main(["campaign", "--json", "risk", "--scenarios", "1"]) == 2
    assert "write the study first" in capsys.readouterr().err


@pytest.mark.slow
def test_one_real_draw_writes_the_summary_it_prints(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """One draw under `none`, flown in process: stdout's object is summary.json's."""
    assert main(["campaign", "--scenarios", "1", "--policy", "none", "--workers", "1",
                 "--out", str(tmp_path), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads((tmp_path / "summary.json").read_text())
    assert printed["failures"][0]["policy"] == "none"


def test_an_unknown_base_scenario_is_an_error_naming_it(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["campaign", "--scenarios", "1", "--base-scenario", "atlantis"]) == 2
    assert "--base-scenario: no shipped scenario 'atlantis'" in capsys.readouterr().err


def test_the_base_scenario_reaches_the_draws_flights() -> None:
    """Each draw of a district campaign is flown in the district's environment."""
    from campaigns.draws import base_scenario, scenario_for
    from campaigns.engine import _draw

    parser = argparse.ArgumentParser()
    cli.register(parser.add_subparsers())
    args = parser.parse_args(["campaign", "--scenarios", "1", "--base-scenario", "district"])
    settings = cli._settings(args)
    flown = scenario_for(_draw(3, settings), base_scenario(settings.base_scenario))
    assert flown.environment.name == "district"
    assert set(flown.waypoint_ids) <= set(flown.environment.waypoint_ids())
