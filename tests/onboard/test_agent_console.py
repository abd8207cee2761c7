"""The rich status view renders an agent snapshot, before and after estimates exist."""

from __future__ import annotations

import io
import math

from rich.console import Console

from onboard.agent import AgentView
from onboard.console import render
from onboard.policy import Health, Phase
from onboard.telemetry import Home, TelemetrySample

HOME = Home(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)


def _text(view: AgentView) -> str:
    out = io.StringIO()
    Console(file=out, width=100).print(render(view))
    return out.getvalue()


def test_view_without_estimates_shows_the_basics() -> None:
    """Before the first assessment the view has mode, phase and mission, and no estimates."""
    view = AgentView(vehicle_s=math.nan, mode="MISSION", phase=Phase.FLYING, mission_items=0,
                     mission_crc32=0, budgets_from_gcs=False, mission_seq=-1, health=None,
                     faults=(), last_decision="", request_id=0, replans=0, sample=None)
    text = _text(view)
    assert "MISSION / flying" in text and "estimates" not in text


def test_view_with_estimates_shows_battery_against_need() -> None:
    """With a sample and an assessment: cells, faults, battery and mission needs."""
    sample = TelemetrySample(time_s=210.0, voltage_v=11.7, cell_voltages_v=(0.0, 3.9, 3.9, 3.9),
                             current_a=18.0, position_enu_m=(0, 0, 30), velocity_enu_m_s=(0, 0, 0))
    health = Health(time_s=210.0, position_enu_m=(0, 0, 30), home=HOME, next_seq=4,
                    battery_time_s=900.0, battery_time_std_s=50.0, battery_time_low_s=820.0,
                    battery_energy_wh=50.0, battery_energy_std_wh=3.0, need_time_s=1000.0, need_energy_wh=55.0,
                    home_time_s=30.0, home_energy_wh=1.5, ground_speed_m_s=6.0)
    view = AgentView(vehicle_s=210.0, mode="HOLD", phase=Phase.WAITING, mission_items=21,
                     mission_crc32=0x4828133, budgets_from_gcs=True, mission_seq=4,
                     health=health, faults=("cell_loss@207s",), last_decision="hold",
                     request_id=181, replans=1, sample=sample)
    text = _text(view)
    assert "cell_loss@207s" in text and "0.00 3.90" in text and "1000" in text
    assert "budgets from GCS" in text
