"""``python -m mavlink_sim.impair``: a bounded run prints its counters; bad arguments exit 2."""

from __future__ import annotations

import json

import pytest

from mavlink_sim.impair.cli import main as cli_main


def test_cli_runs_for_a_bounded_time_and_prints_counters(
        capsys: pytest.CaptureFixture[str]) -> None:
    """``python -m mavlink_sim.impair ... --duration-s`` exits 0 with one JSON object."""
    assert cli_main(["--listen", "127.0.0.1:0", "--forward", "127.0.0.1:9", "--loss", "0.3,0.1",
                     "--duration-s", "0.1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"to_target", "to_client", "clients", "refused_clients"}


def test_cli_bad_arguments_exit_2() -> None:
    """A non-loopback address or a probability above 1 is an argument error (exit 2)."""
    for argv in (["--listen", "10.0.0.1:0", "--forward", "127.0.0.1:9"],
                 ["--listen", "127.0.0.1:0", "--forward", "127.0.0.1:9", "--loss", "1.5"]):
        with pytest.raises(SystemExit) as info:
            cli_main(argv)
        assert info.value.code == 2
