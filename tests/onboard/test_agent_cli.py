"""``onboard run``: exit codes, messages naming the bad field (a port another process holds
included), signing at start-up, clean stop on SIGTERM."""

from __future__ import annotations

import os
import pty
import signal
import subprocess
import sys
import time
import tty
from pathlib import Path

import pytest

from onboard.cli import build_config, build_parser, main
from tests.onboard.integration.wire import ROOT, free_udp_port, simulator, stop
from tests.services import held_udp_port, key_file, refused_port, run_service, warned_unsigned

pytestmark = pytest.mark.timeout(60)


@pytest.mark.parametrize("argv", [["fly"], ["run", "--bogus"], ["run", "--wait", "soon"]])
def test_bad_arguments_exit_2(argv: list[str]) -> None:
    """Unknown subcommands, flags or values exit with code 2."""
    assert main(argv) == 2


def test_a_bad_url_exits_2_naming_the_field(capsys: pytest.CaptureFixture[str]) -> None:
    """--connect with an unknown transport names link.connect and the value."""
    assert main(["run", "--connect", "serial:/dev/ttyS0"]) == 2
    err = capsys.readouterr().err
    assert "link.connect" in err and "serial:/dev/ttyS0" in err


def test_serial_devices_are_accepted_for_connect_and_gcs() -> None:
    """DEVICE,BAUD (pymavlink's serial spelling) or a bare DEVICE, for either link."""
    args = build_parser().parse_args(["run", "--connect", "/dev/ttyACM0,921600",
                                 "--gcs", "/dev/ttyUSB1"])
    config, _ = build_config(args, {})
    assert (config.link.connect, config.link.gcs) == ("/dev/ttyACM0,921600", "/dev/ttyUSB1")


@pytest.mark.parametrize("flag, field", [("--connect", "link.connect"), ("--gcs", "link.gcs")])
def test_a_bad_baud_rate_exits_2_naming_the_field_and_value(
        flag: str, field: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", flag, "/dev/ttyACM0,abc"]) == 2
    err = capsys.readouterr().err
    assert field in err and "'/dev/ttyACM0,abc'" in err and "baud rate 'abc'" in err


def test_no_vehicle_on_a_serial_device_exits_4(capsys: pytest.CaptureFixture[str]) -> None:
    """The agent opens the device and waits on it: nothing there within --wait is exit 4."""
    master, slave = pty.openpty()
    tty.setraw(slave)
    try:
        code = main(["run", "--connect", f"{os.ttyname(slave)},57600", "--wait", "0.5",
                     "--plain"])
    finally:
        os.close(slave)
        os.close(master)
    assert code == 4
    assert "event=no_vehicle" in capsys.readouterr().err


def test_a_missing_serial_device_exits_2_naming_it(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    url = f"{tmp_path}/no-such-tty,57600"
    assert main(["run", "--connect", url, "--wait", "0.5", "--plain"]) == 2
    assert repr(url) in capsys.readouterr().err


def test_a_bad_config_file_exits_2_naming_the_field(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """A wrong type in the YAML names the setting and the value."""
    bad = tmp_path / "agent.yaml"
    bad.write_text("policy:\n  max_replans: lots\n")
    assert main(["run", "--config", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "policy.max_replans" in err and "lots" in err


@pytest.mark.parametrize("flag, value", [("--gcs-system-id", "0"),
                                         ("--gcs-component-id", "256")])
def test_a_gcs_id_out_of_range_exits_2_naming_flag_and_value(
        flag: str, value: str, capsys: pytest.CaptureFixture[str]) -> None:
    """The trusted GCS's ids are 1..255; the message names the flag and the value."""
    assert main(["run", flag, value]) == 2
    err = capsys.readouterr().err
    assert flag in err and repr(value) in err


def test_the_gcs_identity_comes_from_the_environment_then_the_flags() -> None:
    """UAV_AGENT_LINK__GCS_SYSTEM_ID sets the system id; --gcs-component-id the component id."""
    args = build_parser().parse_args(["run", "--gcs-component-id", "200"])
    config, _ = build_config(args, {"UAV_AGENT_LINK__GCS_SYSTEM_ID": "250",
                                    "UAV_AGENT_LINK__GCS_COMPONENT_ID": "150"})
    assert (config.link.gcs_system_id, config.link.gcs_component_id) == (250, 200)


def test_a_gcs_id_out_of_range_in_the_config_names_the_field(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """link.gcs_component_id: 300 in the YAML exits 2 naming the setting and the value."""
    bad = tmp_path / "agent.yaml"
    bad.write_text("link:\n  gcs_component_id: 300\n")
    assert main(["run", "--config", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "link.gcs_component_id" in err and "300" in err


def test_no_vehicle_exits_4(capsys: pytest.CaptureFixture[str]) -> None:
    """Nothing on the port within --wait: exit 4, saying what never arrived."""
    port = free_udp_port()
    assert main(["run", "--connect", f"udpin:127.0.0.1:{port}", "--wait", "0.5", "--plain"]) == 4
    assert "event=no_vehicle" in capsys.readouterr().err


def _agent(args: list[str], **extra_env: str) -> subprocess.Popen[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT), **extra_env)
    return subprocess.Popen([sys.executable, "-m", "onboard.cli", "run", *args], cwd=ROOT,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_sigterm_stops_cleanly() -> None:
    """SIGTERM while waiting for a vehicle: exit 0 and a last event=stopped line."""
    proc = _agent(["--connect", f"udpin:127.0.0.1:{free_udp_port()}", "--wait", "30"])
    assert proc.stderr is not None
    # Its imports take seconds on a loaded machine: signal once it is up, not after a fixed wait.
    first = ""
    for line in proc.stderr:
        first += line
        if "event=starting" in line:
            break
    time.sleep(0.5)  # from its start line to its signal handlers is a few statements
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, first + err
    assert "event=stopped" in err.splitlines()[-1]


@pytest.mark.integration
def test_the_service_holds_and_returns_against_the_simulator() -> None:
    """onboard run against mavlink-sim, no GCS: structured lines for the fault, the hold and
    request, and RTL after the timeout (UAV_AGENT_POLICY__PLAN_TIMEOUT_S=3)."""
    gcs_port, companion_port = free_udp_port(), free_udp_port()
    sim = simulator(scenario="default", start_at_s=195.0, speedup=10.0, gcs_port=gcs_port,
                    companion_port=companion_port)
    agent = _agent(["--connect", f"udpin:127.0.0.1:{companion_port}", "--scenario", "default"],
                   UAV_AGENT_POLICY__PLAN_TIMEOUT_S="3")
    try:
        deadline = time.monotonic() + 20
        lines: list[str] = []
        assert agent.stderr is not None
        while time.monotonic() < deadline:
            line = agent.stderr.readline()
            lines.append(line)
            if "event=decision action=rtl" in line:
                break
    finally:
        agent.send_signal(signal.SIGTERM)
        agent.communicate(timeout=10)
        stop(sim)
    text = "".join(lines)
    assert "event=agent_ready" in text and "event=fault type=cell_loss" in text
    assert "event=decision action=hold_and_request_replan" in text
    assert "event=replan_request_sent" in text and "event=decision action=rtl" in text
    assert agent.returncode == 0


def test_a_vehicle_port_another_process_holds_exits_2_naming_field_and_port() -> None:
    with held_udp_port() as port:
        res = run_service("onboard.cli", ["run", "--connect", f"udpin:127.0.0.1:{port}",
                                          "--wait", "1", "--plain"])
    assert refused_port(res, port, "onboard run") and "link.connect" in res.stderr, res.stderr


def test_a_gcs_port_another_process_holds_exits_2_naming_field_and_port() -> None:
    with held_udp_port() as port:
        res = run_service("onboard.cli", ["run", "--connect", f"udpin:127.0.0.1:{free_udp_port()}",
                                          "--gcs", f"udpin:127.0.0.1:{port}", "--wait", "1",
                                          "--plain"])
    assert refused_port(res, port, "onboard run") and "link.gcs" in res.stderr, res.stderr


def test_the_agent_warns_that_its_links_run_unsigned(capsys: pytest.CaptureFixture[str]) -> None:
    """No key: a WARNING for the vehicle link and one for the --gcs link, on stderr."""
    connect, gcs = (f"udpin:127.0.0.1:{free_udp_port()}" for _ in range(2))
    assert main(["run", "--connect", connect, "--gcs", gcs, "--wait", "0.5", "--plain"]) == 4
    lines = [ln for ln in capsys.readouterr().err.splitlines() if warned_unsigned(ln)]
    assert len(lines) == 2 and connect in lines[0] and gcs in lines[1]


def test_a_key_file_others_may_read_exits_2_naming_file_and_mode(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = key_file(tmp_path, mode=0o604)
    assert main(["run", "--connect", f"udpin:127.0.0.1:{free_udp_port()}", "--signing-key-file",
                 str(path), "--wait", "0.5", "--plain"]) == 2
    assert f"onboard run: error: signing key file {path} has mode 0604" in capsys.readouterr().err


def test_allow_insecure_key_lets_the_agent_start(tmp_path: Path,
                                                 caplog: pytest.LogCaptureFixture,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """Past the key (then no vehicle: exit 4); its warning comes before logging is set up."""
    path = key_file(tmp_path, mode=0o644)
    assert main(["run", "--connect", f"udpin:127.0.0.1:{free_udp_port()}", "--signing-key-file",
                 str(path), "--allow-insecure-key", "--wait", "0.5", "--plain"]) == 4
    assert f"{path} has mode 0644" in caplog.text
    err = capsys.readouterr().err
    assert "signing=on" in err and "running unsigned" not in err


def test_check_accepts_good_settings_without_opening_a_link(
        capsys: pytest.CaptureFixture[str]) -> None:
    """--check exits 0 and says what it would run with (no link is opened)."""
    assert main(["run", "--check", "--scenario", "default", "--connect", "udpin:127.0.0.1:1"]) == 0
    assert "settings ok" in capsys.readouterr().out


def test_check_refuses_a_bad_config_with_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                            ) -> None:
    path = tmp_path / "agent.yaml"
    path.write_text("policy: {plan_timeout_s: -1}\n")
    assert main(["run", "--check", "--config", str(path)]) == 2
    assert "policy.plan_timeout_s" in capsys.readouterr().err
