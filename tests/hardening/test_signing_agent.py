"""The agent with a signing key: a REPLAN_STATUS(uploaded) that matches the mission on the
vehicle, but is unsigned, signed with another key, or a captured signed one resent after newer
GCS frames, is refused and logged; the agent does not resume, and falls back to RTL at its
plan timeout. The signed status itself is obeyed (control)."""

from __future__ import annotations

import dataclasses
import logging
import time
from pathlib import Path
from typing import Any

import pytest

from missions.items import Flavour, ItemRow, rows_crc32
from missions.mavlink.identity import AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID
from missions.mavlink.mission_client import DownloadClient
from onboard.link.modes import Mode
from missions.mavlink.replan import ReplanState
from onboard.policy import ActionKind
from tests.hardening.flight import Flight, GcsPlay, fly
from tests.hardening.procs import processes
from tests.hardening.signed import (FORGERIES, REASONS, WRONG_KEY, client, packed, refusals,
                                    upload)

pytestmark = [pytest.mark.integration, pytest.mark.timeout(90)]


def _download(gcs: Any) -> tuple[ItemRow, ...]:
    down = DownloadClient(target_system=1, target_component=1, source_system=GCS_SYSTEM_ID,
                          source_component=GCS_COMPONENT_ID)
    for m in down.start(time.monotonic()):
        gcs.mav.send(m)
    while not down.done:
        msg = gcs.recv_match(type=["MISSION_COUNT", "MISSION_ITEM_INT"], blocking=True,
                             timeout=0.05)
        now = time.monotonic()
        for m in ([] if msg is None else down.on_message(msg, now)) + down.on_tick(now):
            gcs.mav.send(m)
    return down.result.rows  # type: ignore[union-attr]


def _answer(kind: str | None) -> GcsPlay:
    """Upload a plan (the mission's tail, signed), then the UPLOADED status as ``kind`` says."""
    def answer(gcs: Any, request: Any, flight: Flight) -> None:
        rows = tuple(dataclasses.replace(r, seq=k, current=int(k == 0))
                     for k, r in enumerate(_download(gcs)[5:]))
        upload(gcs, rows)

        def status(mav: Any) -> Any:
            return mav.replan_status_encode(1, AGENT_COMPONENT_ID, request.request_id,
                                            int(ReplanState.UPLOADED), len(rows),
                                            rows_crc32(rows, Flavour.PX4), 42.0, 0)
        if kind is None:
            gcs.mav.send(status(gcs.mav))
            return
        # The forger writes straight to the agent's port (the vehicle's router would refuse
        # it first): same source ids as the GCS.
        key = {"unsigned": None, "wrong_key": WRONG_KEY, "replayed": None}[kind]
        forger = client(f"udpout:127.0.0.1:{flight.companion_port}", key=key)
        try:
            if kind == "replayed":
                frame = packed(gcs, status(gcs.mav))  # signed by the GCS, held back
                gcs.mav.heartbeat_send(6, 8, 0, 0, 4)  # newer frames of that stream
                time.sleep(0.3)
                forger.write(frame)
            else:
                for _ in range(3):
                    forger.mav.send(status(forger.mav))
                    time.sleep(0.05)
        finally:
            forger.close()
    return answer


def _returned(flight: Flight) -> bool:
    return flight.has("mode_set", detail="RTL") and Mode.RTL in flight.modes_seen()


@pytest.mark.parametrize("kind", FORGERIES)
def test_a_forged_replan_status_is_refused_and_rtl_follows_at_the_timeout(
        tmp_path: Path, kind: str, caplog: pytest.LogCaptureFixture) -> None:
    """No download, no resume: the agent waits out its plan timeout and returns."""
    caplog.set_level(logging.WARNING, logger="missions.mavlink.signing")
    with processes(tmp_path) as procs:
        flight = fly(procs, tmp_path, done=_returned, answer=_answer(kind))
    assert not flight.has("status") and not flight.has("verified")
    assert not flight.has("mode_set", detail="MISSION")
    rtl = flight.first("decision", ActionKind.RTL)
    assert "timeout" in rtl.detail
    assert refusals(caplog.records, "REPLAN_STATUS", REASONS[kind]) >= 1


def test_the_signed_status_is_obeyed(tmp_path: Path) -> None:
    """Control: the same UPLOADED, signed by the GCS: verified and resumed in MISSION mode."""
    with processes(tmp_path) as procs:
        flight = fly(procs, tmp_path, answer=_answer(None),
                     done=lambda f: f.has("mode_set", detail="MISSION") and f.has("verified"))
    assert flight.has("status")
