"""`gcs serve` and `onboard run` as services: the example configs hold every setting and load to
the defaults, the systemd units restart on failure but not on a bad config, each service starts
from its example config and stops cleanly on SIGTERM, and one shared environment serves both."""

from __future__ import annotations

import configparser
import os
import re
import shlex
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest
import yaml

from gcs.config import EXAMPLE as GCS_EXAMPLE
from gcs.config import GcsConfig
from gcs.config import load_config as load_gcs_config
from missions.settings import setting_names
from mavlink_sim.settings import EXAMPLE as SIM_EXAMPLE
from mavlink_sim.settings import SimSettings, load_sim_settings
from onboard.config import EXAMPLE as AGENT_EXAMPLE
from onboard.config import AgentConfig
from onboard.config import load_config as load_agent_config
from tests.gcs.fakes import free_udp_port
from tests.services import ROOT, service_env

UNITS = ROOT / "docs" / "services"
EXAMPLES = [(GCS_EXAMPLE, GcsConfig), (AGENT_EXAMPLE, AgentConfig), (SIM_EXAMPLE, SimSettings)]
TIMESTAMP = re.compile(r"\d{4}-\d\d-\d\d[ T]\d\d:\d\d")


def _keys(data: dict[str, object], prefix: str = "") -> set[str]:
    out: set[str] = set()
    for key, value in data.items():
        if isinstance(value, dict):
            out |= _keys(value, f"{prefix}{key}.")
        else:
            out.add(f"{prefix}{key}")
    return out


@pytest.mark.parametrize("path, cls", EXAMPLES, ids=["gcs", "agent", "sim"])
def test_the_example_lists_every_setting(path: Path, cls: type) -> None:
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    assert _keys(data) == set(setting_names(cls))


@pytest.mark.parametrize("path, cls", EXAMPLES, ids=["gcs", "agent", "sim"])
def test_every_setting_in_the_example_is_commented(path: Path, cls: type) -> None:
    """A comment on the setting's line or on the line above it."""
    lines = path.read_text(encoding="utf-8").splitlines()
    bare = []
    for k, line in enumerate(lines):
        m = re.match(r"^\s*([a-z_]+):(.*)$", line)
        if m is None or not m.group(2).strip():  # a section or a list follows
            continue
        if "#" not in m.group(2) and not lines[k - 1].lstrip().startswith("#"):
            bare.append(m.group(1))
    assert not bare


def test_the_examples_load_to_the_defaults() -> None:
    assert load_gcs_config(GCS_EXAMPLE, {}) == GcsConfig()
    assert load_agent_config(AGENT_EXAMPLE, {}) == AgentConfig()
    assert load_sim_settings(SIM_EXAMPLE, {}) == SimSettings()


def test_the_examples_are_package_data() -> None:
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    shipped = data["tool"]["setuptools"]["package-data"]
    for path in (GCS_EXAMPLE, AGENT_EXAMPLE):
        package, *rest = path.relative_to(ROOT).parts
        assert any(Path(*rest).match(glob) for glob in shipped[package])


def _unit(name: str) -> configparser.RawConfigParser:
    parser = configparser.RawConfigParser(strict=True)
    parser.optionxform = str  # type: ignore[assignment, method-assign]
    parser.read_string((UNITS / name).read_text(encoding="utf-8"))
    return parser


@pytest.mark.parametrize("name, example", [("uav-gcs.service", GCS_EXAMPLE),
                                           ("uav-agent.service", AGENT_EXAMPLE)])
def test_the_unit_restarts_on_failure_but_not_on_a_bad_config(name: str, example: Path) -> None:
    service = _unit(name)["Service"]
    assert service["Restart"] == "on-failure"
    assert "2" in service["RestartPreventExitStatus"].split()
    assert service["EnvironmentFile"].startswith("-")  # optional
    argv = shlex.split(service["ExecStart"])
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))[
        "project"]["scripts"]
    assert Path(argv[0]).is_absolute() and Path(argv[0]).name in scripts
    config = Path(argv[argv.index("--config") + 1])
    assert config.is_absolute() and config.suffix == ".yaml"
    assert example.name.replace(".example", "").split(".")[0] in config.name  # gcs, agent
    # the command line is one the real parser takes
    module = scripts[Path(argv[0]).name].split(":")[0]
    parser = __import__(module, fromlist=["build_parser"]).build_parser()
    args = parser.parse_args(argv[1:])
    assert args.config == config


def test_one_environment_serves_both_services(monkeypatch: pytest.MonkeyPatch,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    """Each service reads its own prefix and leaves the other's alone."""
    from onboard.cli import main as onboard_main

    env = {"UAV_GCS_CONNECT": "udpin:0.0.0.0:14550", "UAV_GCS_WORKERS": "3",
           "UAV_AGENT_LINK__CONNECT": "udpin:0.0.0.0:14541", "UAV_AGENT_PERIOD_S": "5"}
    assert load_gcs_config(None, env).workers == 3
    assert load_agent_config(None, env).link.connect == "udpin:0.0.0.0:14541"
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    assert onboard_main(["run", "--check"]) == 0
    assert "connect=udpin:0.0.0.0:14541" in capsys.readouterr().out
    monkeypatch.setenv("UAV_AGENT_LINK__CONECT", "x")
    assert onboard_main(["run", "--check"]) == 2
    assert "UAV_AGENT_LINK__CONECT: unknown setting" in capsys.readouterr().err


def _until(proc: subprocess.Popen[str], stream: object, marker: str,
           timeout_s: float = 120.0) -> str:
    seen = ""
    deadline = time.monotonic() + timeout_s
    for line in stream:  # type: ignore[attr-defined]
        seen += line
        if marker in line or time.monotonic() > deadline:
            break
    assert marker in seen, seen
    return seen


@pytest.mark.integration
def test_gcs_serve_starts_from_its_example_and_logs_for_journald(tmp_path: Path) -> None:
    """Ports and workers overridden by UAV_GCS_*; stderr made the journal stream (as systemd
    does: JOURNAL_STREAM names it), so lines carry a priority and no timestamp; SIGTERM: 0."""
    read_fd, write_fd = os.pipe()
    st = os.fstat(write_fd)
    env = service_env(UAV_GCS_CONNECT=f"udpin:127.0.0.1:{free_udp_port()}",
                      UAV_GCS_WORKERS="1", UAV_GCS_STATE_DIR=str(tmp_path),
                      JOURNAL_STREAM=f"{st.st_dev}:{st.st_ino}")
    proc = subprocess.Popen([sys.executable, "-m", "gcs", "serve", "--config", str(GCS_EXAMPLE)],
                            cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=write_fd,
                            stdin=subprocess.DEVNULL, text=True, start_new_session=True)
    os.close(write_fd)
    with os.fdopen(read_fd, encoding="utf-8") as stderr:
        try:
            seen = _until(proc, stderr, "event=serving")
            proc.send_signal(signal.SIGTERM)
            assert proc.wait(30) == 0
            seen += stderr.read()
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait(10)
    lines = [line for line in seen.splitlines() if line.strip()]
    assert lines and all(re.match(r"^<[0-7]>", line) for line in lines), seen
    assert not any(TIMESTAMP.search(line) for line in lines), seen


@pytest.mark.integration
def test_onboard_run_starts_from_its_example_and_stops_on_sigterm() -> None:
    """The vehicle port overridden by UAV_AGENT_LINK__CONNECT; text lines with timestamps off
    the journal; SIGTERM while waiting for the vehicle: exit 0."""
    env = service_env(UAV_AGENT_LINK__CONNECT=f"udpin:127.0.0.1:{free_udp_port()}")
    proc = subprocess.Popen([sys.executable, "-m", "onboard.cli", "run", "--config",
                             str(AGENT_EXAMPLE), "--wait", "60", "--plain"], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, text=True, start_new_session=True)
    try:
        assert proc.stderr is not None
        seen = _until(proc, proc.stderr, "event=starting")
        time.sleep(0.5)  # from its start line to its signal handlers is a few statements
        proc.send_signal(signal.SIGTERM)
        _, rest = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
    assert proc.returncode == 0, seen + rest
    assert TIMESTAMP.search(seen) and "event=stopped" in rest
