"""The GCS daemon fuzzed: valid-CRC frames with mutated payloads of every type
it consumes (REPLAN_REQUEST, HEARTBEAT, MISSION_*, telemetry, ...), then a real request must
still be planned and uploaded. In process through the link's receive path (the bulk), and over
UDP to its port with signing on. bench/bench_fuzz.py runs the same at 10^5 inputs."""

from __future__ import annotations

import asyncio
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest

from tests.gcs.fakes import process_pool  # noqa: F401  (fixture)
from tests.hardening.fuzz import fuzz_gcs
from tests.hardening.signed import KEY

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]


def test_fuzzed_in_process_the_daemon_refuses_cleanly_and_still_plans(
        process_pool: ProcessPoolExecutor, tmp_path: Path) -> None:  # noqa: F811
    """3000 mutated frames into the link's receive path: no traceback, no hang, refusals that
    name the field, and the next real request is uploaded."""
    report = asyncio.run(fuzz_gcs(inputs=3000, seed=7, executor=process_pool,
                                  state_dir=tmp_path))
    assert (report.crashes, report.hangs) == (0, 0), report.crash_samples
    assert report.alive and report.still_serving, report.check
    assert report.refusals_logged > 0
    assert any("reason=bad_request" in k and "detail=" in k for k in report.refusal_kinds)


def test_fuzzed_over_udp_and_signed_the_daemon_still_plans(
        process_pool: ProcessPoolExecutor, tmp_path: Path) -> None:  # noqa: F811
    """2000 validly signed mutated frames (a few with a broken signature or a replayed
    timestamp) sent to the daemon's port: no traceback, no hang, the real request uploaded."""
    report = asyncio.run(fuzz_gcs(inputs=2000, seed=8, executor=process_pool,
                                  state_dir=tmp_path, key=KEY, via="udp"))
    assert (report.crashes, report.hangs) == (0, 0), report.crash_samples
    assert report.alive and report.still_serving, report.check
