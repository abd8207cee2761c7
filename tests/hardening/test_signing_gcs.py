"""``gcs serve`` with a signing key (a real process): a REPLAN_REQUEST that is unsigned, signed
with another key, or a captured signed frame resent after newer ones is refused and logged, and
gets no REPLAN_STATUS (nothing planned); the same request signed with the key is answered."""

from __future__ import annotations

import re
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.hardening.procs import Proc, processes
from tests.hardening.signed import (FORGERIES, KEY, REASONS, WRONG_KEY, client, key_file,
                                    leaks_key, packed)
from tests.mavlink_sim.live import free_udp_port
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID

pytestmark = [pytest.mark.integration, pytest.mark.timeout(90)]


def request(mav: Any, request_id: int) -> Any:
    """A plausible REPLAN_REQUEST from vehicle 1's companion, near the default home."""
    return mav.replan_request_encode(
        GCS_SYSTEM_ID, GCS_COMPONENT_ID, request_id, 200000, 473977420, 85455940, 30.0, 3, 900.0,
        150.0, 20.0, 15.0, 30.0, 3.0, 1, 0.25, 0.5, -0.3, 1.0, 0.0)


class Vehicle:
    """Heartbeats from 1/1 (signed) so the daemon knows the vehicle."""

    def __init__(self, port: int) -> None:
        self.conn = client(f"udpout:127.0.0.1:{port}", key=KEY, link_id=10, system=1, component=1)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, daemon=True)
        self._thread.start()

    def _beat(self) -> None:
        while not self._stop.is_set():
            self.conn.mav.heartbeat_send(2, 12, 1 | 128, (4 << 16) | (4 << 24), 4)
            self._stop.wait(0.3)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2)
        self.conn.close()


@pytest.fixture(scope="module")
def daemon(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Proc, int]]:
    tmp = tmp_path_factory.mktemp("gcs_signed")
    port = free_udp_port()
    with processes(tmp) as procs:
        proc = procs.start("gcs_serve", [
            "gcs", "serve", "--connect", f"udpin:127.0.0.1:{port}", "--plain", "--scenario",
            "default", "--workers", "1", "--state-dir", str(tmp / "state"),
            "--signing-key-file", str(key_file(tmp))])
        vehicle = Vehicle(port)
        try:
            proc.wait_line(r"event=vehicle_seen", 40.0)
            yield proc, port
        finally:
            vehicle.close()


def _statuses(proc: Proc, request_id: int, after: int) -> list[str]:
    rx = re.compile(rf"event=replan_status .*request={request_id}\b")
    return [ln for ln in proc.text()[after:].splitlines() if rx.search(ln)]


@pytest.mark.parametrize("kind", FORGERIES)
def test_a_forged_replan_request_is_refused_and_logged(daemon: tuple[Proc, int],
                                                       kind: str) -> None:
    """No REPLAN_STATUS for the forged request; a signing refusal of REPLAN_REQUEST with the
    reason in the daemon's log; a signed request afterwards is answered (the link is fine)."""
    proc, port = daemon
    forged_id, genuine_id = {"unsigned": (101, 102), "wrong_key": (201, 202),
                             "replayed": (301, 302)}[kind]
    key = {"unsigned": None, "wrong_key": WRONG_KEY, "replayed": KEY}[kind]
    mark = len(proc.text())
    agent = client(f"udpout:127.0.0.1:{port}", key=key, link_id=20, system=1,
                   component=AGENT_COMPONENT_ID)
    try:
        if kind == "replayed":
            captured = packed(agent, request(agent.mav, forged_id))
            agent.mav.heartbeat_send(18, 8, 0, 0, 4)  # the stream moves on
            time.sleep(0.2)
            agent.write(captured)  # resent later, behind a newer frame of its stream
        else:
            for _ in range(3):
                agent.mav.send(request(agent.mav, forged_id))
                time.sleep(0.1)
        proc.wait_line(rf"signing link 1: refused REPLAN_REQUEST .*{REASONS[kind]}", 5.0,
                       after=mark)
        time.sleep(1.0)
        assert _statuses(proc, forged_id, mark) == []
    finally:
        agent.close()
    genuine = client(f"udpout:127.0.0.1:{port}", key=KEY, link_id=22, system=1,
                     component=AGENT_COMPONENT_ID)
    try:
        genuine.mav.send(request(genuine.mav, genuine_id))
        proc.wait_line(rf"event=replan_status .*request={genuine_id}\b", 10.0, after=mark)
    finally:
        genuine.close()
    assert not leaks_key(proc.text())


def test_a_signed_request_from_another_identity_is_refused_and_logged(
        daemon: tuple[Proc, int]) -> None:
    """Correctly signed, but from 1/77 (not an onboard agent): ignored with a WARNING naming the
    sender, no status; from 9/191 (an agent of a vehicle whose autopilot was never heard):
    REFUSED no_mission."""
    proc, port = daemon
    mark = len(proc.text())
    other = client(f"udpout:127.0.0.1:{port}", key=KEY, link_id=23, system=1, component=77)
    stranger = client(f"udpout:127.0.0.1:{port}", key=KEY, link_id=24, system=9,
                      component=AGENT_COMPONENT_ID)
    try:
        for _ in range(3):
            other.mav.send(request(other.mav, 401))
            stranger.mav.send(request(stranger.mav, 402))
            time.sleep(0.1)
        proc.wait_line(r"event=untrusted_sender type=REPLAN_REQUEST sender=1/77 signed=True",
                       5.0, after=mark)
        refused = proc.wait_line(r"event=replan_status .*sysid=9 request=402\b", 5.0, after=mark)
        time.sleep(0.5)
        assert _statuses(proc, 401, mark) == []
    finally:
        other.close()
        stranger.close()
    assert "state=refused" in refused and "reason=no_mission" in refused, refused
    assert proc.text()[mark:].count("event=untrusted_sender") == 1  # once per sender


def test_a_bad_key_file_is_refused_with_exit_2(tmp_path: Path) -> None:
    """A key file that cannot be read: exit 2 with a message naming the file, not a traceback."""
    with processes(tmp_path) as procs:
        proc = procs.start("gcs_serve", [
            "gcs", "serve", "--connect", f"udpin:127.0.0.1:{free_udp_port()}", "--plain",
            "--scenario", "default", "--signing-key-file", str(tmp_path / "missing.key")])
        proc.popen.wait(30)
    assert proc.popen.returncode == 2, proc.text()
    assert "missing.key" in proc.text() and "Traceback" not in proc.text()
