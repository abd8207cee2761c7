"""Real autopilots in software-in-the-loop, started for one test each on 127.0.0.1.

The binaries are the user's own builds, found through environment variables:

- ``ARDUPILOT_SITL``: ArduCopter's SITL binary (``build/sitl/bin/arducopter``);
  ``ARDUPILOT_DEFAULTS`` the parameter file it starts from (default: the checkout's
  ``Tools/autotest/default_params/copter.parm`` three folders above the binary).
- ``PX4_SITL``: PX4's SITL binary (``build/px4_sitl_default/bin/px4``), run with its built-in
  simulator SIH, headless; its ``etc`` folder beside ``bin``.

Each runs in its own scratch folder (parameters, logs, EEPROM) in its own process group, so a
test leaves nothing behind. Both start at the shipped scenarios' geodetic origin.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from gcs.sitl.autopilot import stop_group

ORIGIN_LAT_DEG, ORIGIN_LON_DEG, ORIGIN_ALT_M = 47.397742, 8.545594, 488.0
ARDUPILOT_GCS_URL = "tcp:127.0.0.1:5760"  # SERIAL0: SITL waits for this client before it runs
ARDUPILOT_COMPANION_URL = "tcp:127.0.0.1:5762"  # SERIAL1
PX4_GCS_URL = "udpin:127.0.0.1:14550"  # PX4's GCS instance sends here
PX4_COMPANION_URL = "udpin:127.0.0.1:14540"  # its onboard instance sends here


@dataclass(frozen=True, slots=True, kw_only=True)
class Autopilot:
    name: str  # ardupilot | px4
    gcs_url: str
    companion_url: str
    workdir: Path
    log: Path


def _binary(variable: str, what: str) -> Path:
    value = os.environ.get(variable)
    if not value:
        pytest.skip(f"{variable} is not set: the path of {what}")
    path = Path(value)
    if not path.is_file() or not os.access(path, os.X_OK):
        pytest.fail(f"{variable}={value}: not an executable file")
    return path


@contextlib.contextmanager
def ardupilot(workdir: Path, *, speedup: float = 1.0) -> Iterator[Autopilot]:
    binary = _binary("ARDUPILOT_SITL", "ArduCopter's SITL binary (build/sitl/bin/arducopter)")
    defaults = Path(os.environ.get("ARDUPILOT_DEFAULTS") or (
        binary.parents[3] / "Tools" / "autotest" / "default_params" / "copter.parm"))
    if not defaults.is_file():
        pytest.fail(f"ARDUPILOT_DEFAULTS={defaults}: no such parameter file")
    workdir.mkdir(parents=True, exist_ok=True)
    log = workdir / "arducopter.log"
    home = f"{ORIGIN_LAT_DEG},{ORIGIN_LON_DEG},{ORIGIN_ALT_M},0"
    with log.open("wb") as out:
        proc = subprocess.Popen(
            [str(binary), "--model", "+", "--speedup", f"{speedup:g}", "--defaults",
             str(defaults), "--home", home, "-I0"],
            cwd=workdir, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            start_new_session=True)
    try:
        _wait_for_text(log, "Waiting for connection", proc, timeout_s=60)
        _wait_for_ardupilot_missions(ARDUPILOT_GCS_URL, timeout_s=90)
        yield Autopilot(name="ardupilot", gcs_url=ARDUPILOT_GCS_URL,
                        companion_url=ARDUPILOT_COMPANION_URL, workdir=workdir, log=log)
    finally:
        stop_group(proc)


@contextlib.contextmanager
def px4(workdir: Path) -> Iterator[Autopilot]:
    binary = _binary("PX4_SITL", "PX4's SITL binary (build/px4_sitl_default/bin/px4)")
    etc = binary.parents[1] / "etc"
    if not etc.is_dir():
        pytest.fail(f"PX4_SITL={binary}: no etc folder at {etc}")
    workdir.mkdir(parents=True, exist_ok=True)
    log = workdir / "px4.log"
    env = {**os.environ, "PX4_SYS_AUTOSTART": "10040", "PX4_SIMULATOR": "sihsim",
           "PX4_SIM_MODEL": "sihsim_quadx",
           # SIH takes its start position in 1e-7 degrees.
           "PX4_HOME_LAT": str(round(ORIGIN_LAT_DEG * 1e7)),
           "PX4_HOME_LON": str(round(ORIGIN_LON_DEG * 1e7))}
    with contextlib.suppress(FileNotFoundError):
        os.unlink("/tmp/px4-sock-0")  # left by an instance that was killed
    with log.open("wb") as out:
        proc = subprocess.Popen([str(binary), "-d", "-w", str(workdir), str(etc)], cwd=workdir,
                                env=env, stdout=out, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True)
    try:
        _wait_for_text(log, "Startup script returned", proc, timeout_s=60)
        yield Autopilot(name="px4", gcs_url=PX4_GCS_URL, companion_url=PX4_COMPANION_URL,
                        workdir=workdir, log=log)
    finally:
        stop_group(proc)
        with contextlib.suppress(FileNotFoundError):
            os.unlink("/tmp/px4-sock-0")


def _wait_for_ardupilot_missions(url: str, *, timeout_s: float) -> None:
    """Until ArduPilot takes a mission: for its first seconds it answers MAV_MISSION_NO_SPACE.

    The first client on SERIAL0 also lets the SITL start."""
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(url, source_system=254, source_component=158)
    try:
        assert conn.wait_heartbeat(timeout=30) is not None, f"no heartbeat on {url}"
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            conn.mav.mission_count_send(1, 1, 1, 0)
            reply = conn.recv_match(type=["MISSION_REQUEST", "MISSION_REQUEST_INT",
                                          "MISSION_ACK"], blocking=True, timeout=1)
            if reply is not None and reply.get_type() != "MISSION_ACK":
                # ArduPilot takes no cancel: finish the probe with home alone in row 0.
                conn.mav.mission_item_int_send(
                    1, 1, 0, 0, 16, 0, 1, 0, 0, 0, 0, round(ORIGIN_LAT_DEG * 1e7),
                    round(ORIGIN_LON_DEG * 1e7), ORIGIN_ALT_M, 0)
                ack = conn.recv_match(type="MISSION_ACK", blocking=True, timeout=3)
                assert ack is not None and ack.type == 0, f"probe upload: {ack}"
                return
            time.sleep(1.0)
        pytest.fail(f"ArduPilot refused every mission for {timeout_s:g} s")
    finally:
        conn.close()


def _wait_for_text(log: Path, text: str, proc: subprocess.Popen[bytes], *,
                   timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(f"the autopilot exited ({proc.returncode}): {log.read_text()[-2000:]}")
        if text in log.read_text(errors="replace"):
            return
        time.sleep(0.2)
    pytest.fail(f"no {text!r} from the autopilot within {timeout_s:g} s: "
                f"{log.read_text(errors='replace')[-2000:]}")


def plain_download(url: str) -> list[Any]:
    """The vehicle's mission as a plain pymavlink client (254/158) sees it, not our protocol
    code."""
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(url, source_system=254, source_component=158)
    try:
        assert conn.wait_heartbeat(timeout=30) is not None, f"no heartbeat on {url}"
        count = None
        for _ in range(5):
            conn.mav.mission_request_list_send(1, 1, 0)
            count = conn.recv_match(type="MISSION_COUNT", blocking=True, timeout=3)
            if count is not None:
                break
        assert count is not None, "no MISSION_COUNT"
        items = []
        for seq in range(count.count):
            item = None
            for _ in range(5):
                conn.mav.mission_request_int_send(1, 1, seq, 0)
                item = conn.recv_match(type="MISSION_ITEM_INT", blocking=True, timeout=3)
                if item is not None and item.seq == seq:
                    break
            assert item is not None and item.seq == seq, f"no item {seq}"
            items.append(item)
        conn.mav.mission_ack_send(1, 1, 0, 0)
        return items
    finally:
        conn.close()
