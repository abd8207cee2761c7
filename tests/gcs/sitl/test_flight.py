"""The run record of a SITL flight, from what the autopilot reported and the agent logged."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs.sitl.flight import _record
from gcs.sitl.link import Watch
from missions.loader import load_scenario

AGENT_LOG = """\
2026-12-18 19:19:30,000 INFO onboard.agent sysid=1 event=assessment vehicle_s=190.0 next_seq=4 \
battery_time_s=1500 battery_time_low_s=1400 need_time_s=900 battery_energy_wh=90.00 \
need_energy_wh=60.00
2026-12-18 19:19:35,500 INFO onboard.link.vehicle event=replan_request_sent request=84 x=1
2026-12-18 19:20:30,000 INFO onboard.agent sysid=1 event=assessment vehicle_s=410.0 next_seq=9 \
battery_time_s=223 battery_time_low_s=180 need_time_s=120 battery_energy_wh=12.00 \
need_energy_wh=8.00
"""


def _flown(tmp_path: Path, **watch: object) -> dict[str, object]:
    from datetime import datetime

    scenario = load_scenario("default")
    log = tmp_path / "agent.log"
    log.write_text(AGENT_LOG)
    sent = datetime.strptime("2026-12-18 19:19:35,500", "%Y-%m-%d %H:%M:%S,%f").timestamp()
    base = scenario.environment.base
    lla = scenario.environment.to_geodetic((base.east_m + 1.0, base.north_m, 0.0))
    state = Watch(reached=["W53", "W08", "X1"], resumed_at=[sent - 5.0, sent + 1.86],
                  position_lla=(float(lla[0]), float(lla[1]), float(lla[2])), disarmed=True)
    for name, value in watch.items():
        setattr(state, name, value)
    return _record(scenario, state, log, replanning=True)


def test_landing_within_5_m_of_base_is_landed_at_base(tmp_path: Path) -> None:
    record = _flown(tmp_path)
    assert record["outcome"] == "landed_at_base"
    assert record["distance_to_base_m"] == pytest.approx(1.0, abs=0.05)


def test_the_margin_is_the_agents_last_estimate(tmp_path: Path) -> None:
    assert _flown(tmp_path)["margin_s"] == 223.0


def test_latency_runs_from_the_request_to_the_next_resume(tmp_path: Path) -> None:
    """A resume before the request (an earlier one) does not count."""
    assert _flown(tmp_path)["replan_latency_s"] == pytest.approx(1.86, abs=1e-3)


def test_reward_counts_originals_and_alternates(tmp_path: Path) -> None:
    """W53 and W08 are originals (5 each), X1 is not (1)."""
    assert _flown(tmp_path)["reward"] == 11.0


def test_landing_away_from_base_is_landed_elsewhere(tmp_path: Path) -> None:
    assert _flown(tmp_path, position_lla=(47.0, 8.0, 400.0))["outcome"] == "landed_elsewhere"
