"""``mavlink-sim run`` end to end: exit codes, outcome line and file, truth log, SIGTERM, and
what it refuses or warns about at start-up (a held port, an unsigned link, an open key file)."""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from mavlink_sim.cli import main
from tests.mavlink_sim.live import free_udp_port, gcs_client, wait_for
from tests.services import held_udp_port, key_file, refused_port, run_service

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("argv", [["run", "--speedup", "x"], ["run", "--speedup", "0"],
                                  ["run", "--link", "tcp:1.2.3.4:5"], ["fly"],
                                  ["run", "--flavour", "inav"]])
def test_bad_arguments_exit_2(argv: list[str]) -> None:
    """Unparseable or out-of-range arguments exit with code 2."""
    assert main(argv) == 2


def test_malformed_scenario_names_file_and_field(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """A scenario with a bad field exits 2 and the message names the file and the field."""
    bad = tmp_path / "bad.yaml"
    source = (ROOT / "missions/data/scenarios/default.yaml").read_text()
    env = (ROOT / "missions/data/environments/urban.yaml").as_posix()
    bad.write_text(source.replace("../environments/urban.yaml", env)
                   .replace("series_cells: 4", "series_cells: many"))
    assert main(["run", "--scenario", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml" in err and "series_cells" in err


def _sim(args: list[str], gcs_port: int) -> subprocess.Popen[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(
        [sys.executable, "-m", "mavlink_sim", "run", "--gcs-port", str(gcs_port),
         "--companion-port", str(free_udp_port()), *args],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.integration
def test_fault_flight_ends_in_failure_with_outcome_and_log(tmp_path: Path) -> None:
    """From 1100 s at 50x the faulty pack cuts off short of base: the outcome line says so,
    the outcome file matches it and the truth log ends with it."""
    log, out = tmp_path / "truth.jsonl", tmp_path / "outcome.json"
    proc = _sim(["--speedup", "50", "--start-at", "1100", "--exit-on-end", "--log", str(log),
                 "--outcome", str(out)], free_udp_port())
    stdout, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 0, stderr
    printed = json.loads(stdout.strip().splitlines()[-1])
    assert printed["result"] == "failed" and "cut-off" in printed["reason"]
    assert len(printed["waypoints"]) == 12 and printed["distance_to_base_m"] > 5
    assert json.loads(out.read_text()) == printed
    lines = log.read_text().splitlines()
    assert json.loads(lines[-1])["outcome"]["result"] == "failed"
    assert json.loads(lines[0])["t_s"] <= 1.0  # the fast-forward is in the log too


@pytest.mark.integration
def test_sigterm_exits_cleanly_and_flushes_the_log(tmp_path: Path) -> None:
    """A waiting vehicle killed with SIGTERM exits 0 with its log complete."""
    log = tmp_path / "truth.jsonl"
    port = free_udp_port()
    gcs = gcs_client(port)
    proc = _sim(["--log", str(log)], port)
    try:
        assert wait_for(gcs, "HEARTBEAT", timeout_s=15) is not None
    finally:
        proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=15)
        gcs.close()
    assert proc.returncode == 0, stderr
    assert json.loads(stdout.strip().splitlines()[-1])["result"] == "not_finished"
    assert "outcome" in json.loads(log.read_text().splitlines()[-1])


def test_a_udpin_link_on_a_port_another_process_holds_exits_2_naming_it() -> None:
    """One error line naming the port, not the traceback of asyncio's bind."""
    with held_udp_port(reuse_address=True) as port:
        res = run_service("mavlink_sim", ["run", "--link", f"udpin:127.0.0.1:{port}"])
    assert refused_port(res, port, "mavlink-sim run"), res.stderr


def _short_run(*extra: str) -> list[str]:
    """A run that ends by itself after a moment of vehicle time, on ports nobody uses."""
    return ["run", "--until", "0.2", "--gcs-port", str(free_udp_port()), "--companion-port",
            str(free_udp_port()), *extra]


def test_every_link_warns_at_start_that_it_runs_unsigned(
        caplog: pytest.LogCaptureFixture) -> None:
    assert main(_short_run()) == 0
    unsigned = [r for r in caplog.records if "running unsigned" in r.getMessage()]
    assert [r.levelno for r in unsigned] == [logging.WARNING] * 2  # the gcs and companion links


def test_a_key_file_others_may_read_exits_2_naming_file_and_mode(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = key_file(tmp_path, mode=0o644)
    assert main(_short_run("--signing-key-file", str(path))) == 2
    assert f"mavlink-sim run: error: signing key file {path} has mode 0644" in capsys.readouterr().err


def test_allow_insecure_key_lets_the_simulator_start(tmp_path: Path,
                                                     caplog: pytest.LogCaptureFixture) -> None:
    path = key_file(tmp_path, mode=0o644)
    assert main(_short_run("--signing-key-file", str(path), "--allow-insecure-key")) == 0
    assert f"{path} has mode 0644" in caplog.text and "running unsigned" not in caplog.text
