"""Telemetry messages -> TelemetrySample: the vehicle clock, ENU about home, raw battery values."""

from __future__ import annotations

import math
from typing import Any

import pytest

from onboard.link.assembler import TelemetryAssembler
from tests.onboard.integration.wire import PX4_MISSION_MODE, wire

HOME = (473977420, 85455940, 488000)


def _feed(a: TelemetryAssembler, *builders: Any, system: int = 1) -> list[Any]:
    return [s for b in builders if (s := a.on_message(wire(b, system=system))) is not None]


def _battery(mav: Any, cells_mv: list[int] | None = None, current_ca: int = 1500) -> Any:
    volts = (cells_mv or [3900, 3850, 3900, 3900]) + [65535] * 6
    return mav.battery_status_encode(0, 0, 0, 2500, volts[:10], current_ca, 1200, -1, 90, 0, 0,
                                     [0, 0, 0, 0])


def _ready(a: TelemetryAssembler, ms: int = 123_400) -> None:
    _feed(a,
          lambda m: m.heartbeat_encode(2, 12, 129, PX4_MISSION_MODE, 4),
          lambda m: m.home_position_encode(*HOME, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0),
          lambda m: m.system_time_encode(0, ms),
          lambda m: m.global_position_int_encode(ms, HOME[0] + 900, HOME[1], 518000, 30000,
                                                 600, -300, -100, 0),
          lambda m: m.mission_current_encode(4, 21, 2, 1),
          lambda m: m.vfr_hud_encode(7.5, 6.7, 0, 50, 518.0, 0.0))


def test_one_sample_per_battery_status_on_the_vehicle_clock() -> None:
    """The sample carries time_boot_ms as time, the raw cells, current and charge drawn."""
    a = TelemetryAssembler(system_id=1, series_cells=4)
    _ready(a)
    [s] = _feed(a, _battery)
    assert s.time_s == pytest.approx(123.4)
    assert s.cell_voltages_v == (3.9, 3.85, 3.9, 3.9)
    assert s.voltage_v == pytest.approx(15.55)
    assert s.current_a == pytest.approx(15.0) and s.consumed_ah == pytest.approx(1.2)
    assert s.mode == "MISSION" and s.mission_seq == 4 and s.airspeed_m_s == pytest.approx(7.5)


def test_position_is_enu_about_home_with_height_above_home() -> None:
    """900e-7 deg north of home is ~10 m north; up is relative_alt; NED velocity becomes ENU."""
    a = TelemetryAssembler(system_id=1, series_cells=4)
    _ready(a)
    [s] = _feed(a, _battery)
    east, north, up = s.position_enu_m
    assert abs(east) < 0.01 and north == pytest.approx(10.0, abs=0.05) and up == 30.0
    assert s.velocity_enu_m_s == pytest.approx((-3.0, 6.0, 1.0))  # vz -1 m/s down is climbing


def test_no_sample_before_home_or_a_repeat_at_the_same_instant() -> None:
    """Without HOME_POSITION nothing is assembled; a second BATTERY_STATUS at one time is dropped."""
    a = TelemetryAssembler(system_id=1, series_cells=4)
    _feed(a, lambda m: m.heartbeat_encode(2, 12, 129, PX4_MISSION_MODE, 4),
          lambda m: m.system_time_encode(0, 1000))
    assert _feed(a, _battery) == [] and not a.ready
    _ready(a, ms=2000)
    assert len(_feed(a, _battery, _battery)) == 1


def test_other_systems_are_ignored() -> None:
    """A second vehicle on the same port changes nothing of ours."""
    a = TelemetryAssembler(system_id=1, series_cells=4)
    _ready(a)
    assert _feed(a, lambda m: m.system_time_encode(0, 999_000), _battery, system=2) == []
    assert a.time_s == pytest.approx(123.4)


def test_a_shorted_group_reads_near_zero_and_unknown_current_falls_back() -> None:
    """A 0 mV cell stays in the sample; current -1 takes SYS_STATUS's current instead."""
    a = TelemetryAssembler(system_id=1, series_cells=4)
    _ready(a)
    _feed(a, lambda m: m.sys_status_encode(0, 0, 0, 0, 15000, 1234, 80, 0, 0, 0, 0, 0, 0))
    [s] = _feed(a, lambda m: _battery(m, [0, 3850, 3900, 3900], current_ca=-1))
    assert s.cell_voltages_v[0] == 0.0 and s.current_a == pytest.approx(12.34)


def test_pack_only_voltage_is_split_over_the_series_groups() -> None:
    """An autopilot that reports one pack voltage still gives the filter four groups."""
    a = TelemetryAssembler(system_id=1, series_cells=4)
    _ready(a)
    [s] = _feed(a, lambda m: _battery(m, [15600] + [65535] * 3))
    assert s.cell_voltages_v == pytest.approx((3.9,) * 4)
    assert not math.isnan(s.voltage_v)


def test_a_vehicle_reboot_restarts_the_clock_once_two_frames_agree() -> None:
    """time_boot_ms going back to 5 s on two frames is a reboot: samples follow the new clock."""
    a = TelemetryAssembler(system_id=1, series_cells=4)
    _ready(a, ms=600_000)
    assert _feed(a, _battery)
    _feed(a, lambda m: m.system_time_encode(0, 5_000))
    assert a.time_s == pytest.approx(600.0)  # one frame alone is not believed
    _feed(a, lambda m: m.system_time_encode(0, 5_200))
    [s] = _feed(a, _battery)
    assert s.time_s == pytest.approx(5.2)


def test_an_out_of_range_position_is_refused_and_counted() -> None:
    """GLOBAL_POSITION_INT at latitude 132 deg keeps the last good position."""
    a = TelemetryAssembler(system_id=1, series_cells=4)
    _ready(a)
    [before] = _feed(a, _battery)
    _feed(a, lambda m: m.global_position_int_encode(123_500, 1_320_000_000, HOME[1], 518000,
                                                    30000, 0, 0, 0, 0))
    [after] = _feed(a, _battery)
    assert a.refused == 1
    assert after.position_enu_m == before.position_enu_m
