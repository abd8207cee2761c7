"""``onboard bench``: the driver imported from the bench package, a clear error without it."""

from __future__ import annotations

import argparse
import sys
import types
from pathlib import Path

import pytest

import bench.onboard
from onboard import cli


def test_bench_runs_the_driver_with_the_options(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """The options reach the driver's run(); its exit code is the command's."""
    seen: list[argparse.Namespace] = []
    fake = types.ModuleType(cli.BENCH_MODULE)
    fake.run = lambda args: seen.append(args) or 0  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, cli.BENCH_MODULE, fake)
    monkeypatch.setattr(bench.onboard, "flights", fake, raising=False)
    out = tmp_path / "bench.json"
    assert cli.main(["bench", "--seeds", "2", "--fault-free", "3", "--json", str(out)]) == 0
    assert [(a.seeds, a.fault_free, a.json) for a in seen] == [(2, 3, str(out))]


def test_bench_without_the_driver_exits_2_naming_it(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """An install without the bench package says which module is missing."""
    for name in ("bench", "bench.onboard", cli.BENCH_MODULE):  # import: ModuleNotFoundError
        monkeypatch.setitem(sys.modules, name, None)
    assert cli.main(["bench"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("onboard bench: error: ") and cli.BENCH_MODULE in err
