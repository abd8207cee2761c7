"""Several vehicles at once: one `mavlink-sim run --vehicles N` process, N onboard
agents in this process (one event loop), one `gcs serve`; every vehicle hits the default
scenario's cell loss within a few seconds of the others and asks for a replan.

Asserted from the parts' own records: every vehicle got a plan, verified it (count and CRC32)
and resumed; the daemon's recorded receipt -> uploaded time is within its deadline for every
vehicle; and no vehicle flies another's mission: the CRC32 of the plan made for sysid k (the
worker's), the one uploaded to k, the one agent k verified from its own vehicle and the one it
holds at the end are the same, for every k.

Both use a 3 s deadline, not the scenario's 1.5 s: the machines this runs on are shared, and a
2-core box under other load builds a problem in 0.3-0.7 s instead of 0.09 s and uploads it in
up to 0.7 s instead of 0.1 s; the benchmark (bench/bench_fleet.py) measures the 1.5 s.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from bench.bench_fleet import FleetRun, FleetSpec, run_fleet

pytestmark = [pytest.mark.integration]


def _check(run: FleetRun) -> None:
    n = run.spec.vehicles
    assert len(run.vehicles) == n
    assert run.request_window_s <= 10.0, run.request_window_s
    for v in run.vehicles:
        where = f"vehicle {v.system_id}; logs in {run.log_dir}"
        assert v.outcome == "resume", where
        assert v.request_to_resume_s > 0, where
        assert v.receipt_to_uploaded_s <= run.deadline_s, (v.receipt_to_uploaded_s, where)
        assert v.planned_crc32 != 0, where
        assert v.planned_crc32 == v.uploaded_crc32 == v.verified_crc32 == v.final_crc32, where


@pytest.mark.slow  # over 10 s: make test-all runs it
@pytest.mark.timeout(120)
def test_five_vehicles_replan_at_once_each_on_its_own_mission_within_the_deadline(
        tmp_path: Path) -> None:
    """Five vehicles, requests within about a second (speed-up 4 to the fault, stagger 0.4 s of
    flight), two planner workers: all five resumed on their own verified plans, every one
    uploaded within the 3 s deadline counted from the daemon's receipt."""
    run = run_fleet(FleetSpec(vehicles=5, start_at_s=198.0, stagger_s=0.4, speedup=4.0,
                              deadline_s=3.0, solo=False, wall_limit_s=60.0), tmp_path)
    _check(run)


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_twenty_vehicles_replan_within_ten_seconds_each_on_its_own_mission(
        tmp_path: Path) -> None:
    """Twenty vehicles whose requests span under 10 s (stagger 0.45 s at speed-up 1): all twenty
    resumed on their own verified plans, each uploaded within the 3 s deadline from receipt."""
    run = run_fleet(FleetSpec(vehicles=20, stagger_s=0.45, deadline_s=3.0, solo=False), tmp_path)
    _check(run)
