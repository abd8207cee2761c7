"""The replan path under loss: a lost final REPLAN_STATUS is repeated (and the agent asks
again when statuses stop), whole replans through the impairment proxy at 30% loss per link end
with the vehicle flying the planned mission, and one over the telemetry radio resumes with the
waits stretched to its round trip. bench/bench_lossy_replan.py measures rates and latency at
0-50% and on the radio."""

from __future__ import annotations

import asyncio
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest

from bench.bench_lossy_replan import run_level
from gcs.services.requests import FINAL_REPEAT_S
from gcs.services.store import MissionStore
from missions.items import Flavour
from missions.mavlink.replan import ReplanState
from missions.scenario import Scenario
from tests.gcs.fakes import (
    FakeAgent,
    FakeVehicle,
    endpoints,
    free_udp_port,
    make_daemon,
    process_pool,  # noqa: F401  (fixture)
    serving,
    wait_until,
)
from tests.gcs.test_daemon import hover_request, seq_after, upload_original

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]


def test_the_final_status_is_repeated_for_a_few_seconds_then_stops(
        default_scenario: Scenario, process_pool: ProcessPoolExecutor,  # noqa: F811
        tmp_path: Path) -> None:
    """One request: UPLOADED reaches the agent several times within FINAL_REPEAT_S (so one lost
    copy does not strand it), and no more copies come once that window has passed."""
    port = free_udp_port()
    vehicle, agent = FakeVehicle(port), FakeAgent(port)
    store = MissionStore(tmp_path)
    counts: dict[str, int] = {}

    async def run() -> None:
        daemon = make_daemon(default_scenario, port=port, executor=process_pool,
                             store=store)
        async with serving(daemon):
            await upload_original(daemon, default_scenario, system_id=1,
                                  flavour=Flavour.PX4, store=store)
            agent.request(hover_request(default_scenario, next_seq=seq_after(
                default_scenario, Flavour.PX4, 3)))
            assert await wait_until(lambda: agent.final_for(1) is not None, timeout_s=8.0)

            def uploaded() -> int:
                return sum(h.msg.state == ReplanState.UPLOADED for h in agent.statuses_for(1))

            await asyncio.sleep(FINAL_REPEAT_S + 0.6)
            counts["window"] = uploaded()
            await asyncio.sleep(1.5)
            counts["after"] = uploaded() - counts["window"]

    with endpoints(vehicle, agent):
        asyncio.run(run())
    assert counts["window"] >= 4
    assert counts["after"] == 0


@pytest.mark.slow
def test_whole_replans_at_30_percent_loss_resume_the_planned_mission(
        process_pool: ProcessPoolExecutor, tmp_path: Path) -> None:  # noqa: F811
    """Two replans with 30% loss on the GCS and the companion link, each way: both resumed,
    the simulator flies exactly the uploaded mission, and it never flew another one."""
    level = asyncio.run(run_level(loss=0.3, n=2, seed=3, gap_s=3.5, pool=process_pool,
                                  state_dir=tmp_path))
    # Resumed, in time or not: the time target belongs to the benchmark.
    assert all(t.outcome == "resumed" and t.truth_crc_ok for t in level.trials), \
        [(t.outcome, t.phases_s) for t in level.trials]
    assert level.violations == 0 and level.checks > 0


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_a_replan_over_the_radio_resumes_with_waits_stretched_to_its_round_trip(
        process_pool: ProcessPoolExecutor, tmp_path: Path) -> None:  # noqa: F811
    """The GCS link a telemetry radio (300 ms each way, 10% loss, 57,600 bit/s), at the shipped
    settings: a 40-odd-item upload with readback takes far longer than the 30 s plan timeout, yet
    the replan resumes, because the agent's wait and the GCS's bound both grew past it."""
    level = asyncio.run(run_level(loss=0.0, n=1, seed=1, gap_s=3.5, pool=process_pool,
                                  state_dir=tmp_path, radio=True))
    [trial] = level.trials
    assert trial.outcome == "resumed" and trial.truth_crc_ok, (trial.outcome, trial.events)
    assert trial.latency_s > 30.0  # what the unstretched plan timeout would have allowed
    assert trial.agent_wait_s > trial.latency_s and trial.gcs_bound_s > trial.latency_s
    assert level.violations == 0
