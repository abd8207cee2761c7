"""`gcs upload` while a QGroundControl-like client uploads its own mission to the same autopilot.

The client (255/190, plain pymavlink) starts a 3-item upload on the autopilot's other port and
answers each item request 1.5 s late, so its upload is under way for about 4.5 s. `gcs upload`
starts as soon as the autopilot asked the client for its first item: the autopilot refuses it
(PX4 with MAV_MISSION_ERROR, ArduPilot with MAV_MISSION_DENIED) until the client's upload is
done, the GCS asks again, and its mission is the one the autopilot ends up holding. The
client's upload completes undisturbed.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from missions.items import Flavour, mission_to_rows
from missions.loader import load_scenario
from missions.plan_items import original_mission
from tests.sitl.autopilots import (
    ORIGIN_LAT_DEG, ORIGIN_LON_DEG, Autopilot, ardupilot, plain_download, px4,
)
from tests.sitl.px4_flight import start_gcs_instance

pytestmark = [pytest.mark.sitl, pytest.mark.integration, pytest.mark.timeout(300)]

BIN = Path(sys.executable).parent
ITEM_DELAY_S = 1.5
CLIENT_ITEMS = 3


@dataclass
class SlowUpload:
    """What the QGC-like client saw of its own upload."""

    first_request_at_s: float | None = None
    ack: int | None = None
    ack_at_s: float | None = None
    failure: str = ""
    started: threading.Event = field(default_factory=threading.Event)


def _slow_upload(url: str, seen: SlowUpload) -> None:
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(url, source_system=255, source_component=190)
    try:
        if conn.wait_heartbeat(timeout=30) is None:
            seen.failure = f"no heartbeat on {url}"
            return
        lat, lon = round(ORIGIN_LAT_DEG * 1e7), round(ORIGIN_LON_DEG * 1e7)
        conn.mav.mission_count_send(1, 1, CLIENT_ITEMS, 0)
        first_asked_s: dict[int, float] = {}  # the autopilot re-requests an item every 250 ms
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:
            msg = conn.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
                                  blocking=True, timeout=0.1)
            if msg is None or getattr(msg, "target_component", 190) not in (0, 190):
                continue
            now_s = time.monotonic()
            if msg.get_type() == "MISSION_ACK":
                seen.ack, seen.ack_at_s = int(msg.type), now_s
                return
            if seen.first_request_at_s is None:
                seen.first_request_at_s = now_s
                seen.started.set()
            seq = int(msg.seq)
            if now_s - first_asked_s.setdefault(seq, now_s) >= ITEM_DELAY_S:
                conn.mav.mission_item_int_send(1, 1, seq, 3, 16, 0, 1, 0, 0, 0, 0,
                                               lat + 100 * seq, lon, 20.0 + seq, 0)
        seen.failure = "no MISSION_ACK within 60 s"
    finally:
        seen.started.set()
        conn.close()


@dataclass(frozen=True, slots=True, kw_only=True)
class Ports:
    autopilot: Autopilot
    qgc_url: str
    gcs_url: str


@pytest.fixture(params=["ardupilot", "px4"])
def ports(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[Ports]:
    if request.param == "px4":
        with px4(tmp_path / "px4") as ap:
            time.sleep(5.0)  # the mavlink module takes commands once the startup script ran
            start_gcs_instance()
            yield Ports(autopilot=ap, qgc_url=ap.gcs_url, gcs_url="udpin:127.0.0.1:14560")
    else:
        with ardupilot(tmp_path / "ardupilot") as ap:
            yield Ports(autopilot=ap, qgc_url=ap.companion_url, gcs_url=ap.gcs_url)


def test_an_upload_refused_while_another_client_uploads_goes_up_after_it(
        ports: Ports, tmp_path: Path) -> None:
    seen = SlowUpload()
    client = threading.Thread(target=_slow_upload, args=(ports.qgc_url, seen), daemon=True)
    client.start()
    assert seen.started.wait(60.0) and seen.first_request_at_s is not None, seen.failure
    res = subprocess.run(
        [str(BIN / "gcs"), "upload", "--scenario", "default", "--connect", ports.gcs_url,
         "--vehicle", "1", "--wait", "60", "--state-dir", str(tmp_path / "state")],
        capture_output=True, text=True, timeout=150, stdin=subprocess.DEVNULL,
        env={**os.environ, "MAVLINK20": "1"})
    done_at_s = time.monotonic()
    client.join(70.0)
    print(res.stderr)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "busy" in res.stderr  # the autopilot refused it at least once, and it asked again
    assert seen.ack == 0 and seen.ack_at_s is not None, seen.failure
    assert seen.ack_at_s < done_at_s
    flavour = Flavour.ARDUPILOT if ports.autopilot.name == "ardupilot" else Flavour.PX4
    want = mission_to_rows(original_mission(load_scenario("default")).mission, flavour)
    got = plain_download(ports.qgc_url)
    assert len(got) == len(want)
    assert [g.command for g in got[1:]] == [w.command for w in want[1:]]
