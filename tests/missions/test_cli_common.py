"""missions.cli_common: the version lookup and the --json option every command line shares."""

from __future__ import annotations

import argparse
import json
from importlib import metadata
from pathlib import Path

import pytest

from missions import cli_common
from missions.cli_common import (
    CliParser, add_json_option, json_on_stdout, package_version, pyproject_version, walk_parsers,
    write_json,
)


def test_the_version_is_the_installed_distributions() -> None:
    assert package_version() == metadata.version("uav-replan")


def test_without_an_installed_distribution_the_version_comes_from_pyproject(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A source tree that was never installed still answers --version."""
    def missing(name: str) -> str:
        raise metadata.PackageNotFoundError(name)
    monkeypatch.setattr(metadata, "version", missing)
    assert package_version() == pyproject_version(cli_common.PYPROJECT) != "unknown"


def test_an_unreadable_pyproject_gives_unknown(tmp_path: Path) -> None:
    assert pyproject_version(tmp_path / "missing.toml") == "unknown"


def test_version_prints_prog_and_version_on_stdout(capsys: pytest.CaptureFixture[str]) -> None:
    parser = CliParser(prog="tool")
    with pytest.raises(SystemExit) as info:
        parser.parse_args(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out == f"tool {package_version()}\n"


def test_subcommands_inherit_version(capsys: pytest.CaptureFixture[str]) -> None:
    """add_subparsers makes CliParsers, so `tool sub --version` answers too."""
    parser = CliParser(prog="tool")
    parser.add_subparsers().add_parser("sub")
    with pytest.raises(SystemExit):
        parser.parse_args(["sub", "--version"])
    assert capsys.readouterr().out.startswith("tool sub ")


@pytest.mark.parametrize("argv, json_dest, on_stdout", [
    ([], None, False), (["--json"], "-", True), (["--json", "out.json"], "out.json", False)])
def test_json_alone_means_stdout_and_with_a_file_that_file(
        argv: list[str], json_dest: str | None, on_stdout: bool) -> None:
    parser = argparse.ArgumentParser()
    add_json_option(parser, "the result")
    args = parser.parse_args(argv)
    assert (args.json, json_on_stdout(args)) == (json_dest, on_stdout)


def test_json_on_stdout_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    write_json({"a": [1, 2], "b": "x"}, "-")
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and json.loads(out) == {"a": [1, 2], "b": "x"}


def test_json_to_a_file_creates_its_directory(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "new" / "doc.json"
    write_json({"a": 1}, path)
    assert json.loads(path.read_text()) == {"a": 1}
    assert capsys.readouterr().out == ""


def test_walk_parsers_yields_each_subcommand_once() -> None:
    parser = CliParser(prog="tool")
    sub = parser.add_subparsers()
    sub.add_parser("a", aliases=["alias-of-a"])
    sub.add_parser("b").add_subparsers().add_parser("c")
    assert [p.prog for p in walk_parsers(parser)] == ["tool", "tool a", "tool b", "tool b c"]
