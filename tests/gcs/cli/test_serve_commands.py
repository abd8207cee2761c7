"""``gcs serve`` / ``gcs upload`` / ``gcs start``: every ``--connect`` spelling, serial included,
a listening port another process holds, and signing at start-up (unsigned links warn, key files
others may read are refused)."""

from __future__ import annotations

import os
import pty
import signal
import socket
import subprocess
import sys
import tty
from collections.abc import Iterator
from pathlib import Path

import pytest

from gcs.cli import build_parser, main
from gcs.cli.serve_commands import config_from
from gcs.link import operator
from gcs.link.operator import StartResult
from tests.services import (
    ROOT, descendants, held_udp_port, key_file, kill_left, refused_port, run_service,
    service_env, still_running, warned_unsigned,
)

SERIAL = "/dev/ttyACM0,921600"
COMMANDS = ("serve", "upload", "start")


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def pty_device() -> Iterator[str]:
    """A pseudo-terminal's device path: a serial port with nothing on the far end."""
    master, slave = pty.openpty()
    tty.setraw(slave)
    yield os.ttyname(slave)
    os.close(slave)
    os.close(master)


@pytest.mark.parametrize("command", ["serve", "upload"])
def test_serve_and_upload_take_a_serial_device(command: str) -> None:
    args = build_parser().parse_args([command, "--connect", SERIAL, "--connect",
                                      "udpin:0.0.0.0:14550"])
    assert config_from(args).connect == (SERIAL, "udpin:0.0.0.0:14550")


def test_start_takes_a_serial_device(monkeypatch: pytest.MonkeyPatch) -> None:
    opened: list[str] = []

    def arm_and_start(url: str, **_: object) -> StartResult:
        opened.append(url)
        return StartResult(system_id=1, armed_s=0.1, started_s=0.2)

    monkeypatch.setattr(operator, "arm_and_start", arm_and_start)
    assert main(["start", "--connect", SERIAL, "--json"]) == 0
    assert opened == [SERIAL]


@pytest.mark.parametrize("command", COMMANDS)
def test_a_bad_baud_rate_exits_2_naming_the_value(command: str,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    assert main([command, "--connect", "/dev/ttyACM0,abc"]) == 2
    err = capsys.readouterr().err
    assert "'/dev/ttyACM0,abc'" in err and "baud rate 'abc'" in err


@pytest.mark.parametrize("command", COMMANDS)
def test_a_colon_before_the_baud_rate_exits_2_with_the_comma_spelling(
        command: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([command, "--connect", "/dev/ttyUSB0:57600"]) == 2
    assert "/dev/ttyUSB0,57600" in capsys.readouterr().err


def test_a_missing_serial_device_exits_2_naming_it(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    url = f"{tmp_path}/no-such-tty,57600"
    assert main(["upload", "--connect", url, "--state-dir", str(tmp_path), "--wait", "0.3"]) == 2
    assert repr(url) in capsys.readouterr().err


@pytest.mark.integration
def test_upload_over_a_serial_device_with_nothing_on_it_exits_4(pty_device: str,
                                                                tmp_path: Path) -> None:
    """The link opens the device and listens: no heartbeat within --wait is exit 4."""
    code = main(["upload", "--scenario", "default", "--connect", f"{pty_device},57600",
                 "--state-dir", str(tmp_path), "--wait", "0.3"])
    assert code == 4


@pytest.mark.parametrize("reuse_address", [False, True], ids=["plain", "so_reuseaddr"])
def test_serve_on_a_port_another_process_holds_exits_2_naming_it(reuse_address: bool,
                                                                 tmp_path: Path) -> None:
    """A second daemon (or MAVProxy, which binds as pymavlink does) on 14550 must not start
    and silently share the vehicle's traffic."""
    with held_udp_port(reuse_address=reuse_address) as port:
        res = run_service("gcs", ["serve", "--connect", f"udpin:127.0.0.1:{port}", "--plain",
                                  "--state-dir", str(tmp_path)])
    assert refused_port(res, port, "gcs serve"), res.stderr


def test_upload_on_a_port_another_process_holds_exits_2_naming_it(tmp_path: Path) -> None:
    with held_udp_port() as port:
        res = run_service("gcs", ["upload", "--scenario", "default", "--connect",
                                  f"udpin:127.0.0.1:{port}", "--state-dir", str(tmp_path),
                                  "--wait", "1"])
    assert refused_port(res, port, "gcs upload"), res.stderr


def test_serve_warns_at_start_that_its_links_run_unsigned(tmp_path: Path) -> None:
    proc = subprocess.Popen([sys.executable, "-m", "gcs", "serve", "--connect",
                             f"udpin:127.0.0.1:{free_port()}", "--plain", "--workers", "1",
                             "--state-dir", str(tmp_path)], cwd=ROOT, env=service_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        assert proc.stderr is not None
        seen = ""
        for line in proc.stderr:
            seen += line
            if "running unsigned" in line:
                break
    finally:
        proc.terminate()
        proc.communicate(timeout=30)
    assert warned_unsigned(seen), seen


@pytest.mark.parametrize("command", ["upload", "start"])
def test_upload_and_start_warn_that_their_link_runs_unsigned(
        command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """No vehicle answers (exit 4), but the warning came first."""
    argv = [command, "--connect", f"udpin:127.0.0.1:{free_port()}", "--wait", "0.3"]
    if command == "upload":
        argv += ["--scenario", "default", "--state-dir", str(tmp_path)]
    assert main(argv) == 4
    assert warned_unsigned(capsys.readouterr().err)


@pytest.mark.parametrize("command", COMMANDS)
def test_a_key_file_others_may_read_exits_2_naming_file_and_mode(
        command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = key_file(tmp_path, mode=0o644)
    state = [] if command == "start" else ["--state-dir", str(tmp_path)]
    assert main([command, "--connect", f"udpin:127.0.0.1:{free_port()}", "--signing-key-file",
                 str(path), *state]) == 2
    err = capsys.readouterr().err
    assert f"gcs {command}: error: signing key file {path} has mode 0644" in err and "Traceback" not in err


def test_allow_insecure_key_accepts_it_with_a_warning(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    """The explicit flag gets past the key (then no vehicle answers: exit 4)."""
    path = key_file(tmp_path, mode=0o640)
    assert main(["upload", "--scenario", "default", "--connect",
                 f"udpin:127.0.0.1:{free_port()}", "--signing-key-file", str(path),
                 "--allow-insecure-key", "--state-dir", str(tmp_path), "--wait", "0.3"]) == 4
    err = capsys.readouterr().err
    assert f"{path} has mode 0640" in err and "running unsigned" not in err


@pytest.mark.integration
@pytest.mark.parametrize(("signum", "code"), [(signal.SIGHUP, 0), (signal.SIGKILL, -9)])
def test_a_stopped_or_killed_serve_leaves_no_planner_worker(signum: int, code: int,
                                                            tmp_path: Path) -> None:
    """SIGHUP (a closed terminal) stops the daemon in order (exit 0) with its pool; after
    SIGKILL the workers see their parent die and stop themselves."""
    proc = subprocess.Popen([sys.executable, "-m", "gcs", "serve", "--connect",
                             f"udpin:127.0.0.1:{free_port()}", "--plain", "--workers", "2",
                             "--state-dir", str(tmp_path)], cwd=ROOT, env=service_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    workers: dict[int, int] = {}
    try:
        assert proc.stderr is not None
        for line in proc.stderr:
            if "event=serving" in line:  # the pool is started and warm by then
                break
        workers = descendants(proc.pid)
        assert len(workers) >= 2
        os.kill(proc.pid, signum)
        assert proc.wait(30) == code
        assert not still_running(workers)
    finally:
        kill_left(workers)
        if proc.poll() is None:
            proc.kill()
        proc.communicate(timeout=10)


@pytest.mark.integration
def test_ctrl_c_on_the_terminal_stops_serve_and_its_workers_without_a_traceback(
        tmp_path: Path) -> None:
    """Ctrl-C reaches the whole foreground group, the planner workers included: the daemon
    stops in order (exit 0) and no worker prints a KeyboardInterrupt traceback."""
    proc = subprocess.Popen([sys.executable, "-m", "gcs", "serve", "--connect",
                             f"udpin:127.0.0.1:{free_port()}", "--plain", "--workers", "2",
                             "--state-dir", str(tmp_path)], cwd=ROOT, env=service_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        assert proc.stderr is not None
        for line in proc.stderr:
            if "event=serving" in line:
                break
        assert len(descendants(proc.pid)) >= 2
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == 0
        assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-2000:]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate(timeout=10)
