"""`gcs upload`, `gcs start` and `onboard run` beside real autopilots (ArduPilot and PX4 SITL).

What the autopilot kept is read back by a plain pymavlink client, not by our own code, and
compared with what was meant: the same commands, positions within 1e-7 degrees, altitudes
within a centimetre.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from missions.plan_items import original_mission
from missions.items import Flavour, mission_to_rows
from missions.loader import load_scenario
from tests.sitl.autopilots import (
    ORIGIN_LAT_DEG, ORIGIN_LON_DEG, Autopilot, ardupilot, plain_download, px4,
)

pytestmark = [pytest.mark.sitl, pytest.mark.integration, pytest.mark.timeout(300)]

BIN = Path(sys.executable).parent
LAUNCHERS: dict[str, Callable[[Path], Any]] = {"ardupilot": ardupilot, "px4": px4}


@pytest.fixture(params=["ardupilot", "px4"])
def autopilot(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[Autopilot]:
    with LAUNCHERS[request.param](tmp_path / request.param) as running:
        yield running


def _run(argv: list[str], *, timeout_s: float) -> subprocess.CompletedProcess[str]:
    return subprocess.run(argv, capture_output=True, text=True, timeout=timeout_s,
                          stdin=subprocess.DEVNULL, env={**os.environ, "MAVLINK20": "1"})


def _upload(ap: Autopilot, state: Path, *extra: str) -> dict[str, Any]:
    res = _run([str(BIN / "gcs"), "upload", "--scenario", "default", "--connect", ap.gcs_url,
                "--vehicle", "1", "--wait", "60", "--json", "--state-dir", str(state), *extra],
               timeout_s=150)
    assert res.returncode == 0, res.stdout + res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


def _five_item_plan(path: Path) -> Path:
    """A QGroundControl plan: take-off, three waypoints (one dwells, one faces east), land."""
    def item(n: int, command: int, params: list[float | None]) -> dict[str, Any]:
        return {"type": "SimpleItem", "autoContinue": True, "command": command, "doJumpId": n,
                "frame": 3, "params": params}

    lat, lon = ORIGIN_LAT_DEG, ORIGIN_LON_DEG
    items = [
        item(1, 22, [0, 0, 0, None, lat, lon, 20]),
        item(2, 16, [0, 0, 0, None, lat + 0.0003, lon, 25]),
        item(3, 16, [5, 0, 0, None, lat + 0.0003, lon + 0.0004, 25.5]),
        item(4, 16, [0, 0, 0, 90, lat, lon + 0.0004, 30.25]),
        item(5, 21, [0, 0, 0, None, lat, lon, 0]),
    ]
    plan = {"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
            "geoFence": {"circles": [], "polygons": [], "version": 2},
            "rallyPoints": {"points": [], "version": 2},
            "mission": {"version": 2, "firmwareType": 12, "vehicleType": 2, "cruiseSpeed": 10,
                        "hoverSpeed": 5, "items": items,
                        "plannedHomePosition": [lat, lon, 488.0]}}
    path.write_text(json.dumps(plan))
    return path


def _mission_part(ap: Autopilot, rows: list[Any]) -> list[Any]:
    """ArduPilot's row 0 is its home, not a mission item."""
    return rows[1:] if ap.name == "ardupilot" else rows


def _assert_same_items(got: list[Any], want: list[tuple[int, int, int, float]]) -> None:
    assert [g.command for g in got] == [w[0] for w in want]
    for g, (command, x, y, z) in zip(got, want, strict=True):
        if command in (16, 21, 22):
            assert abs(g.x - x) <= 1 and abs(g.y - y) <= 1, (g, x, y)
            assert abs(g.z - z) <= 0.01, (g, z)


def test_a_five_item_plan_is_uploaded_and_kept(autopilot: Autopilot, tmp_path: Path) -> None:
    """`gcs upload --mission FILE.plan` exits 0 and the autopilot holds those five items."""
    plan = _five_item_plan(tmp_path / "five.plan")
    report = _upload(autopilot, tmp_path / "state", "--mission", str(plan))
    got = _mission_part(autopilot, plain_download(autopilot.gcs_url))
    doc = json.loads(plan.read_text())["mission"]["items"]
    want = [(it["command"], round(it["params"][4] * 1e7), round(it["params"][5] * 1e7),
             float(it["params"][6])) for it in doc]
    _assert_same_items(got, want)
    assert report["items"] == len(got) + (1 if autopilot.name == "ardupilot" else 0)


def test_the_scenario_mission_is_uploaded_and_kept(autopilot: Autopilot, tmp_path: Path) -> None:
    """`gcs upload --scenario default` exits 0; the autopilot holds the scenario's mission."""
    _upload(autopilot, tmp_path / "state")
    got = _mission_part(autopilot, plain_download(autopilot.gcs_url))
    flavour = Flavour.ARDUPILOT if autopilot.name == "ardupilot" else Flavour.PX4
    rows = _mission_part(autopilot, mission_to_rows(original_mission(load_scenario("default")).mission,
                                                    flavour))
    _assert_same_items(got, [(r.command, r.x, r.y, r.z) for r in rows])


def test_the_agent_verifies_the_uploaded_mission(autopilot: Autopilot, tmp_path: Path) -> None:
    """`onboard run` downloads what the GCS uploaded and computes the same CRC32 of it."""
    report = _upload(autopilot, tmp_path / "state")
    agent = subprocess.Popen(
        [str(BIN / "onboard"), "run", "--connect", autopilot.companion_url, "--scenario",
         "default", "--plain", "--wait", "60"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, text=True,
        env={**os.environ, "MAVLINK20": "1"})
    lines: list[str] = []
    try:
        deadline = time.monotonic() + 90
        assert agent.stdout is not None
        while time.monotonic() < deadline:
            line = agent.stdout.readline()
            if not line:
                break
            lines.append(line)
            if "event=mission " in line:
                break
    finally:
        agent.terminate()
        agent.wait(timeout=15)
    mission = [ln for ln in lines if "event=mission " in ln]
    assert mission, "".join(lines[-20:])
    assert f"crc32={report['crc32']}" in mission[0], (mission[0], report)


def test_gcs_start_arms_and_flies_the_mission(autopilot: Autopilot, tmp_path: Path) -> None:
    """`gcs start` arms the vehicle and starts the uploaded mission: it climbs."""
    from pymavlink import mavutil

    _upload(autopilot, tmp_path / "state")
    _wait_for_position(autopilot)
    res = _run([str(BIN / "gcs"), "start", "--connect", autopilot.gcs_url, "--vehicle", "1",
                "--wait", "60"], timeout_s=120)
    assert res.returncode == 0, res.stdout + res.stderr
    conn = mavutil.mavlink_connection(autopilot.gcs_url, source_system=254, source_component=158)
    try:
        conn.wait_heartbeat(timeout=30)
        _request_position(conn)
        highest_m, deadline = 0.0, time.monotonic() + 60
        while time.monotonic() < deadline and highest_m < 5.0:
            msg = conn.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=2)
            if msg is not None:
                highest_m = max(highest_m, msg.relative_alt / 1000.0)
        assert highest_m >= 5.0, f"climbed only {highest_m:.1f} m"
    finally:
        conn.close()


def _request_position(conn: Any) -> None:
    conn.mav.command_long_send(1, 1, 511, 0, 33, 200_000, 0, 0, 0, 0, 0)


def _wait_for_position(ap: Autopilot) -> None:
    """Until the autopilot has a position fix (PX4 SIH: about 30 s after boot)."""
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(ap.gcs_url, source_system=254, source_component=158)
    try:
        conn.wait_heartbeat(timeout=30)
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            if ap.name == "ardupilot":
                # AUTO needs the EKF's absolute horizontal position (EKF_POS_HORIZ_ABS), which
                # comes some seconds after GLOBAL_POSITION_INT shows the fix.
                conn.mav.command_long_send(1, 1, 511, 0, 193, 500_000, 0, 0, 0, 0, 0)
                ekf = conn.recv_match(type="EKF_STATUS_REPORT", blocking=True, timeout=2)
                if ekf is not None and ekf.flags & 0x10:
                    return
                continue
            _request_position(conn)
            msg = conn.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=2)
            if msg is not None and msg.lat != 0:
                # Arming checks want the estimator settled a little longer than the first fix.
                time.sleep(10)
                return
        pytest.fail("no position fix within 90 s")
    finally:
        conn.close()
