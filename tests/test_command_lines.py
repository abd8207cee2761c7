"""What every console script in pyproject.toml shares: --version and help on every parser, and
a parser built from light modules only (so --help answers at once)."""

from __future__ import annotations

import argparse
import importlib
import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from missions.cli_common import package_version, walk_parsers

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]

# Each console script's module builds its parser with build_parser().
PARSERS = {name: entry.split(":")[0] for name, entry in SCRIPTS.items()}

# What --help must not load: the numeric and plotting stacks, pymavlink and our dialect, rich,
# yaml, asyncio, and the implementations behind each command.
HEAVY = ("numpy", "scipy", "matplotlib", "pymavlink", "dask", "distributed", "rich", "yaml",
         "asyncio", "missions.mavlink.uav_replan_dialect", "missions.loader", "missions.formats",
         "gcs.daemon", "gcs.planning", "gcs.replan", "gcs.link", "gcs.services", "onboard.agent",
         "onboard.link", "onboard.estimators", "mavlink_sim.server", "mavlink_sim.vehicle",
         "campaigns.engine", "campaigns.cosim")


def _parser(script: str) -> argparse.ArgumentParser:
    return importlib.import_module(PARSERS[script]).build_parser()  # type: ignore[no-any-return]


def _every_parser() -> list[tuple[str, argparse.ArgumentParser]]:
    return [(p.prog, p) for script in sorted(SCRIPTS) for p in walk_parsers(_parser(script))]


EVERY_PARSER = _every_parser()


def test_the_console_scripts_are_the_four_we_check() -> None:
    """A new console script is checked as soon as pyproject.toml declares it."""
    assert sorted(SCRIPTS) == ["gcs", "mavlink-sim", "missions", "onboard"]
    assert all(entry.endswith(":main") for entry in SCRIPTS.values())


@pytest.mark.parametrize("prog, parser", EVERY_PARSER, ids=[p for p, _ in EVERY_PARSER])
def test_every_option_has_help(prog: str, parser: argparse.ArgumentParser) -> None:
    """Every option and positional of every parser says what it is for."""
    missing = [a.option_strings or [a.dest] for a in parser._actions
               if not isinstance(a, argparse._SubParsersAction)
               and (not a.help or a.help == argparse.SUPPRESS)]
    assert not missing, f"{prog}: no help for {missing}"


@pytest.mark.parametrize("prog, parser", EVERY_PARSER, ids=[p for p, _ in EVERY_PARSER])
def test_every_parser_answers_version(prog: str, parser: argparse.ArgumentParser,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    """`prog --version` prints "prog X.Y.Z" (the installed package's version) and exits 0."""
    script, *words = prog.split()
    with pytest.raises(SystemExit) as info:
        _parser(script).parse_args([*words, "--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out == f"{prog} {package_version()}\n"


@pytest.mark.parametrize("script", sorted(SCRIPTS))
def test_building_the_parser_imports_no_heavy_module(script: str) -> None:
    """In a fresh interpreter, importing the CLI and building its whole parser tree loads
    none of HEAVY: the implementations are imported by the handlers."""
    code = (f"import json, sys\nfrom {PARSERS[script]} import build_parser\nbuild_parser()\n"
            "print(json.dumps(sorted(sys.modules)))")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         cwd=ROOT, check=True, timeout=60).stdout
    loaded = json.loads(out)
    heavy = sorted(m for m in loaded if any(m == h or m.startswith(f"{h}.") for h in HEAVY))
    assert not heavy, f"{script}: building the parser imported {heavy}"
