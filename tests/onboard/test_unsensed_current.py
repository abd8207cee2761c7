"""An autopilot that measures no current (PX4's simulated battery, a vehicle without a current
sensor): the modelled current, the agent's choice to use it, and a pack-only voltage that
loses a series group."""

from __future__ import annotations

import dataclasses
import logging
import math
from typing import Any

import numpy as np
import pytest

from missions.performance import GRAVITY_M_S2, PLANNER_ESTIMATE, level_power_w
from onboard.config import AgentConfig, BatteryConfig, ConfigError
from onboard.estimators.cell_model import NEW_CELL
from onboard.estimators.power import modelled_current_a
from onboard.link.assembler import PackSplit, TelemetryAssembler
from onboard.monitor import HealthMonitor
from onboard.telemetry import TelemetrySample
from tests.onboard.test_agent import CONFIG, FakeLink, Run, _run
from tests.onboard.test_link_assembler import _battery, _feed, _ready

pytestmark = pytest.mark.timeout(30)


def _unsensed(time_s: float = 10.0, *, velocity: tuple[float, float, float] = (0.0, 0.0, 0.0),
              volts: float = 15.0) -> TelemetrySample:
    return TelemetrySample(time_s=time_s, voltage_v=volts, cell_voltages_v=(volts / 4,) * 4,
                           current_a=math.nan, current_sensed=False, position_enu_m=(0, 0, 30),
                           velocity_enu_m_s=velocity)


def test_hovering_the_current_is_the_hover_power_over_the_pack_voltage() -> None:
    want = float(level_power_w(0.0, PLANNER_ESTIMATE)) / 15.0
    assert modelled_current_a(_unsensed(), PLANNER_ESTIMATE, (0.0, 0.0)) == pytest.approx(want)


def test_a_climb_adds_its_share_of_the_weight() -> None:
    p = PLANNER_ESTIMATE
    level = modelled_current_a(_unsensed(), p, (0.0, 0.0))
    climbing = modelled_current_a(_unsensed(velocity=(0.0, 0.0, 2.0)), p, (0.0, 0.0))
    want = p.mass_kg * GRAVITY_M_S2 * 2.0 / p.climb_efficiency / 15.0
    assert climbing - level == pytest.approx(want)


def test_a_modelled_current_needs_a_voltage() -> None:
    with pytest.raises(ValueError, match="pack voltage"):
        modelled_current_a(_unsensed(volts=0.0), PLANNER_ESTIMATE, (0.0, 0.0))


def test_the_monitor_feeds_the_filter_the_modelled_current() -> None:
    from onboard.estimators.auxiliary import MissionItemPlan

    items = (MissionItemPlan(position_enu_m=(100.0, 0.0, 30.0)),)
    monitor = HealthMonitor(series_cells=4, parallel_cells=4, cell=NEW_CELL, items=items,
                            launch_enu_m=(0.0, 0.0, 0.0), params=PLANNER_ESTIMATE,
                            rng=np.random.default_rng(0))
    monitor.update(_unsensed(), 10.0)
    assert monitor.battery.estimate is not None
    want = modelled_current_a(_unsensed(), PLANNER_ESTIMATE, (0.0, 0.0))
    assert monitor.battery.estimate.current_a == pytest.approx(want)


def test_the_fallback_defaults_to_the_model() -> None:
    assert AgentConfig().battery.current_fallback == "model"


def test_an_unknown_fallback_is_refused() -> None:
    with pytest.raises(ConfigError, match="current_fallback"):
        BatteryConfig(current_fallback="guess")


def test_no_current_anywhere_makes_an_unsensed_sample() -> None:
    """BATTERY_STATUS and SYS_STATUS both -1: the sample says so, with a NaN current."""
    a = TelemetryAssembler(system_id=1, series_cells=4)
    _ready(a)
    _feed(a, lambda m: m.sys_status_encode(0, 0, 0, 0, 15000, -1, 80, 0, 0, 0, 0, 0, 0))
    [s] = _feed(a, lambda m: _battery(m, current_ca=-1))
    assert not s.current_sensed and math.isnan(s.current_a)


def _split(pack: PackSplit, volts: list[tuple[float, float]]) -> tuple[float, ...] | None:
    out: tuple[float, ...] | None = ()
    for t, v in volts:
        out = pack.split(v, t)
    return out


def test_a_pack_that_drops_by_one_group_reports_that_group_at_zero() -> None:
    """4S at 3.6 V per group, then 10.8 V: three groups at 3.6 V and one shorted."""
    pack = PackSplit(4)
    before = [(t * 0.5, 14.4) for t in range(20)]
    after = [(10.0 + t * 0.5, 10.8) for t in range(4)]
    assert _split(pack, before + after) == pytest.approx((3.6, 3.6, 3.6, 0.0))
    assert pack.live == 3


def test_a_smaller_step_stays_an_even_split() -> None:
    """A 1 V drop of a 4S pack (a load step, ArduPilot's re-based charge) loses no group."""
    pack = PackSplit(4)
    volts = [(t * 0.5, 14.4) for t in range(20)] + [(10.0 + t * 0.5, 13.4) for t in range(10)]
    assert _split(pack, volts) == pytest.approx((3.35,) * 4)


def test_the_group_is_reported_lost_from_the_first_reading_past_half_its_share() -> None:
    """A voltage filter's step: 12.6 V is past half of a group's 3.6 V drop from 14.4 V."""
    pack = PackSplit(4)
    volts = [(t * 0.5, 14.4) for t in range(20)] + [(10.0, 12.6)]
    assert _split(pack, volts) == pytest.approx((4.2, 4.2, 4.2, 0.0))


def test_a_reading_on_the_way_down_is_withheld() -> None:
    """13.3 V: between a quarter and a half of a group's drop from 14.4 V."""
    pack = PackSplit(4)
    assert _split(pack, [(t * 0.5, 14.4) for t in range(20)] + [(10.0, 13.3)]) is None


def test_a_sag_is_withheld_twice_then_split_evenly() -> None:
    pack = PackSplit(4)
    volts = [(t * 0.5, 14.4) for t in range(20)] + [(10.0 + t * 0.5, 13.3) for t in range(3)]
    assert _split(pack, volts) == pytest.approx((3.325,) * 4)


def test_a_lone_low_reading_gives_the_group_back() -> None:
    """One corrupt or sagging reading, then the pack as before: four groups again."""
    pack = PackSplit(4)
    volts = [(t * 0.5, 14.4) for t in range(20)] + [(10.0, 10.8), (10.5, 14.4)]
    assert _split(pack, volts) == pytest.approx((3.6,) * 4) and pack.live == 4


def _fly_unsensed(r: Run) -> Any:
    async def body() -> None:
        for t in range(100, 130):
            r.link.time_s = float(t)
            r.link.sample_q.put_nowait(dataclasses.replace(_unsensed(float(t)),
                                                           mode="MISSION", mission_seq=1))
        await r.settle()
    return body()


def test_with_the_model_fallback_the_agent_assesses(caplog: pytest.LogCaptureFixture) -> None:
    async def body(r: Run) -> None:
        with caplog.at_level(logging.WARNING):
            await _fly_unsensed(r)
        assert r.agent.monitor is not None and r.agent.monitor.battery.estimate is not None
        assert sum("event=current_from_model" in m for m in caplog.messages) == 1
    _run(body)


def test_without_a_fallback_the_agent_makes_no_assessment(
        caplog: pytest.LogCaptureFixture) -> None:
    config = dataclasses.replace(CONFIG, battery=BatteryConfig(current_fallback="none"))

    async def body(r: Run) -> None:
        with caplog.at_level(logging.WARNING):
            await _fly_unsensed(r)
        assert r.agent.monitor is not None and r.agent.monitor.battery.estimate is None
        assert sum("event=no_current" in m for m in caplog.messages) == 1
    _run(body, link=FakeLink(), config=config)
