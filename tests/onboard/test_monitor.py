"""End of discharge predicted at fault + 60 s against the same flight flown on to cut-off."""

from __future__ import annotations

import pytest

from bench.onboard.flights import FlightRecord, FlightSpec, InjectedFault, fly
from mavlink_sim.battery.faults import ChargeLoss
from missions.scenario import FaultType
from onboard.policy import ActionKind, Health, PolicyConfig, PolicyState, decide
from onboard.telemetry import Home
from tests.onboard.conftest import FAULTS

HOME = Home(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)


@pytest.mark.parametrize("name", FAULTS)
def test_eod_within_10_percent_or_60_s(name: str, faulty_flights: dict[str, FlightRecord]) -> None:
    """|predicted - true| <= max(10 % of the true time left, 60 s)."""
    record = faulty_flights[name]
    assert record.prediction is not None
    left = record.true_eod_s - record.prediction.now_s
    assert abs(record.prediction.eod_s - record.true_eod_s) <= max(0.1 * left, 60.0)


@pytest.mark.parametrize("after_s", [60.0, 400.0])
def test_a_charge_step_taken_for_an_unsensed_draw_still_predicts_the_eod(after_s: float) -> None:
    """30 % of the charge lost at once (ArduPilot SITL's SIM_BATT_VOLTAGE re-base): isolated as
    an unsensed draw, yet the end of discharge is within max(10 %, 60 s) of the truth both soon
    after and long after, where reading it as a draw alone over-stated the time left by a third
    and then by half."""
    record = fly(FlightSpec(seed=3, pack_fault=ChargeLoss(fraction=0.3), pack_fault_onset_s=250.0,
                            predict_after_s=after_s))
    assert [(d.type.value, d.sensed) for d in record.detections] == [("parasitic_load", False)]
    assert record.prediction is not None
    left = record.true_eod_s - record.prediction.now_s
    assert abs(record.prediction.eod_s - record.true_eod_s) <= max(0.1 * left, 60.0)


def test_a_real_unsensed_draw_is_still_read_as_a_draw_long_after() -> None:
    """A 8 A draw the sensor misses, 400 s on: the charge-step reading is dropped for it, so the
    end of discharge stays within max(10 %, 60 s) of the truth (kept as the shorter reading, it
    under-stated the time left by two thirds)."""
    fault = InjectedFault(type=FaultType.PARASITIC_LOAD, onset_s=250.0, magnitude=8.0,
                          sensed=False)
    record = fly(FlightSpec(seed=3, fault=fault, predict_after_s=400.0))
    assert record.prediction is not None
    left = record.true_eod_s - record.prediction.now_s
    assert abs(record.prediction.eod_s - record.true_eod_s) <= max(0.1 * left, 60.0)


def test_the_parasitic_power_offered_is_never_negative(monkeypatch: pytest.MonkeyPatch) -> None:
    """An unsensed draw whose estimate swings below zero (PX4 SITL without a current sensor, its
    pack re-based mid-flight) is offered as 0 W, never as a negative load the GCS refuses."""
    from onboard.estimators.battery import BatteryEstimate
    from onboard.monitor import HealthMonitor

    monkeypatch.setattr(BatteryEstimate, "extra_current_a", property(lambda self: -6.6))
    offered: list[float] = []
    assess = HealthMonitor.assess

    def recorded(self: HealthMonitor, now_s: float):  # type: ignore[no-untyped-def]
        out = assess(self, now_s)
        offered.append(out.parasitic_power_w)
        return out

    monkeypatch.setattr(HealthMonitor, "assess", recorded)
    fault = InjectedFault(type=FaultType.PARASITIC_LOAD, onset_s=250.0, magnitude=8.0,
                          sensed=False)
    fly(FlightSpec(seed=3, fault=fault, predict_after_s=30.0))
    assert offered and min(offered) == 0.0


def test_eod_band_brackets_the_mean(faulty_flights: dict[str, FlightRecord]) -> None:
    """The Monte Carlo band is ordered and has a spread."""
    p = faulty_flights["parallel_cell_loss"].prediction
    assert p is not None
    assert p.time_left_p05_s <= p.time_left_s <= p.time_left_p95_s
    assert p.time_left_std_s >= 0.0 and p.energy_left_wh > 0.0


def test_fault_triggers_one_hold_and_request(faulty_flights: dict[str, FlightRecord]) -> None:
    """The observed policy asks for one replan per fault, then falls back to RTL without a GCS."""
    kinds = [kind for _, kind, _ in faulty_flights["series_cell_loss"].triggers]
    assert kinds[:2] == ["hold_and_request_replan", "rtl"]
    assert kinds.count("hold_and_request_replan") == 1


def _short_health(*, settled: bool) -> Health:
    return Health(time_s=100.0, position_enu_m=(0.0, 0.0, 30.0), home=HOME, next_seq=3,
                  battery_time_s=900.0, battery_time_std_s=50.0, battery_time_low_s=800.0,
                  battery_energy_wh=50.0, battery_energy_std_wh=3.0, need_time_s=1000.0,
                  need_energy_wh=60.0, home_time_s=60.0, home_energy_wh=3.0,
                  ground_speed_m_s=6.0, battery_settled=settled)


def test_no_shortfall_call_before_the_battery_settles() -> None:
    """A band that is still the filter's prior does not trigger a shortfall replan."""
    d = decide(PolicyState(), now_s=100.0, config=PolicyConfig(),
               health=_short_health(settled=False))
    assert d.action.kind is ActionKind.CONTINUE


def test_shortfall_called_once_the_battery_settles() -> None:
    """The same numbers from a settled filter do trigger it."""
    d = decide(PolicyState(), now_s=100.0, config=PolicyConfig(),
               health=_short_health(settled=True))
    assert d.action.kind is ActionKind.HOLD_AND_REQUEST_REPLAN

