"""Flight modes, commands and mission following of the simulated vehicle."""

from __future__ import annotations

import math

import numpy as np
import pytest

from missions.commands import MavCmd, MavFrame
from missions.items import ItemRow, mission_to_rows
from missions.mission import Mission, MissionItem, waypoint
from missions.scenario import Fault, FaultType, Scenario
from mavlink_sim.battery import new_pack
from mavlink_sim.vehicle.model import CommandResult, SimVehicle
from mavlink_sim.vehicle.world import pack_spec_for
from mavlink_sim.vehicle.records import FlightMode, Result
from tests.mavlink_sim.conftest import VehicleFactory, airborne_at


def _rows(vehicle: SimVehicle, points: list[tuple[float, float, float, float]],
          land: bool = False) -> tuple[ItemRow, ...]:
    env = vehicle.world.env
    items = []
    for e, n, u, hold in points:
        lat, lon, _ = env.to_geodetic(np.array([e, n, u]))
        items.append(waypoint(lat_deg=float(lat), lon_deg=float(lon), alt_rel_m=u, hold_s=hold))
    if land:
        items.append(MissionItem(command=MavCmd.NAV_RETURN_TO_LAUNCH, frame=MavFrame.MISSION))
    return tuple(mission_to_rows(Mission(items=tuple(items))))


def _run(vehicle: SimVehicle, seconds: float) -> list[str]:
    kinds: list[str] = []
    for _ in range(int(round(seconds / 0.1))):
        vehicle.step(0.1)
        kinds += [e.kind for e in vehicle.drain_events()]
    return kinds


def test_takeoff_climbs_and_then_holds(make_vehicle: VehicleFactory) -> None:
    """TAKEOFF to 20 m ends in HOLD at 20 m above home."""
    v = make_vehicle()
    airborne_at(v, 20.0)
    assert v.mode is FlightMode.HOLD and v.airborne
    assert v.position_enu_m[2] == pytest.approx(20.0, abs=0.3)


def test_cannot_take_off_disarmed(make_vehicle: VehicleFactory) -> None:
    """Take-off needs the vehicle armed."""
    assert make_vehicle().takeoff(10.0) is CommandResult.DENIED


def test_disarm_in_flight_is_denied(make_vehicle: VehicleFactory) -> None:
    """A plain disarm in the air is refused; the vehicle keeps flying."""
    v = airborne_at(make_vehicle())
    assert v.disarm() is CommandResult.DENIED
    assert v.armed and v.airborne


def test_hold_stays_in_place(make_vehicle: VehicleFactory) -> None:
    """In HOLD the vehicle stays within centimetres of where it stopped."""
    v = airborne_at(make_vehicle())
    here = v.position_enu_m
    _run(v, 30.0)
    assert v.position_enu_m == pytest.approx(here, abs=0.05)


def test_mission_reaches_items_in_order_and_dwells(make_vehicle: VehicleFactory) -> None:
    """Items are reached in seq order, and a 20 s hold keeps the vehicle there 20 s."""
    v = airborne_at(make_vehicle())
    e, n, _ = v.position_enu_m
    v.replace_mission(_rows(v, [(e, n - 20.0, 30.0, 20.0), (e, n - 40.0, 30.0, 0.0)]))
    assert v.set_mode(FlightMode.MISSION) is CommandResult.ACCEPTED
    reached: list[tuple[int, float]] = []
    for _ in range(600):
        v.step(0.1)
        reached += [(ev.seq, ev.time_s) for ev in v.drain_events() if ev.kind == "reached"]
    assert [s for s, _ in reached] == [0, 1]
    assert reached[1][1] - reached[0][1] == pytest.approx(20.0 + 20.0 / 6.0 + 2.4, abs=1.5)


def test_upload_in_hold_keeps_holding_at_seq_0(make_vehicle: VehicleFactory) -> None:
    """A new mission arriving in HOLD does not move the vehicle; current seq is 0."""
    v = airborne_at(make_vehicle())
    here = v.position_enu_m
    v.replace_mission(_rows(v, [(50.0, 150.0, 30.0, 0.0)]))
    _run(v, 5.0)
    assert v.mode is FlightMode.HOLD and v.current_seq == 0
    assert v.position_enu_m == pytest.approx(here, abs=0.05)


def test_set_current_outside_the_mission_is_denied(make_vehicle: VehicleFactory) -> None:
    """MISSION_SET_CURRENT past the last item is refused."""
    v = make_vehicle()
    v.replace_mission(_rows(v, [(50.0, 150.0, 30.0, 0.0)]))
    assert v.set_current(1) is CommandResult.DENIED
    assert v.set_current(0) is CommandResult.ACCEPTED


def test_mission_mode_needs_a_mission(make_vehicle: VehicleFactory) -> None:
    """Without items there is nothing to fly: MISSION is denied."""
    assert make_vehicle().set_mode(FlightMode.MISSION) is CommandResult.DENIED


def test_rtl_flies_around_obstacles_and_lands_at_base(make_vehicle: VehicleFactory) -> None:
    """From behind building B07 RTL takes the obstacle-free path and lands at base."""
    v = airborne_at(make_vehicle())
    for east, north in ((60.0, 195.0), (118.0, 195.0), (118.0, 170.0)):
        v.reposition(east, north, 30.0)  # around B07's north side to its east
        _run(v, 25.0)
    assert v.failure is None and v.position_enu_m[:2] == pytest.approx((118.0, 170.0))
    assert v.set_mode(FlightMode.RTL) is CommandResult.ACCEPTED
    _run(v, 120.0)
    out = v.outcome()
    assert out.result is Result.LANDED_AT_BASE, out.reason
    assert v.failure is None


def test_land_descends_where_it_is(make_vehicle: VehicleFactory) -> None:
    """LAND away from base ends as landed_elsewhere, with hover endurance left."""
    v = airborne_at(make_vehicle(), 10.0)
    v.reposition(40.0, 160.0, 10.0)
    _run(v, 20.0)
    v.set_mode(FlightMode.LAND)
    kinds = _run(v, 15.0)
    out = v.outcome()
    assert "landed" in kinds and out.result is Result.LANDED_ELSEWHERE
    assert (out.east_m, out.north_m) == pytest.approx((40.0, 160.0), abs=0.5)
    assert out.flight_left_s > 600


def test_flying_into_an_obstacle_fails_the_flight(make_vehicle: VehicleFactory) -> None:
    """A straight reposition through building B07 is a collision: failed, where it hit."""
    v = airborne_at(make_vehicle())
    v.reposition(130.0, 170.0, 30.0)
    _run(v, 40.0)
    out = v.outcome()
    assert out.result is Result.FAILED and "collision" in out.reason and "B07" in out.reason


def test_battery_cutoff_fails_where_it_is(make_vehicle: VehicleFactory) -> None:
    """A nearly empty pack reaches cut-off in the air: the flight fails there."""
    v = make_vehicle()
    v.pack = new_pack(pack_spec_for(v.world.battery), past_flights=60,
                      rng=np.random.default_rng(0), initial_soc=0.03)
    airborne_at(v, 10.0)
    _run(v, 300.0)
    out = v.outcome()
    assert out.result is Result.FAILED and "cut-off" in out.reason
    assert out.flight_left_s == 0.0


def test_fault_onset_counts_from_takeoff(default_scenario: Scenario,
                                         make_vehicle: VehicleFactory) -> None:
    """The scenario's fault fires onset_s after take-off, not after boot."""
    v = make_vehicle(fault=True)
    _run(v, 300.0)  # on the ground, disarmed: no fault
    assert v.fault_onset_s is None
    airborne_at(v)
    assert default_scenario.fault is not None
    _run(v, default_scenario.fault.onset_s)
    assert v.fault_onset_s is not None
    assert v.flight_time_at(v.fault_onset_s) == pytest.approx(default_scenario.fault.onset_s,
                                                              abs=0.11)
    assert v.pack.active_series == v.world.battery.series_cells - 1


def test_speed_loss_slows_and_costs_power(default_scenario: Scenario,
                                          make_vehicle: VehicleFactory) -> None:
    """A 30 % speed loss caps cruise at 70 % and adds power at the same speed."""
    fault = Fault(type=FaultType.SPEED_LOSS, onset_s=0.0, magnitude=0.3)
    healthy = airborne_at(make_vehicle())
    faulty = airborne_at(make_vehicle(fault=fault))
    assert faulty.cruise_speed_m_s() == pytest.approx(0.7 * healthy.cruise_speed_m_s())
    assert faulty.power_w > healthy.power_w + 10.0


def test_unsensed_parasitic_load_escapes_the_current_sensor(make_vehicle: VehicleFactory
                                                            ) -> None:
    """An unsensed 5 A draw drains the pack but the measured current misses it."""
    v = airborne_at(make_vehicle(fault=Fault(type=FaultType.PARASITIC_LOAD, onset_s=0.0,
                                             magnitude=5.0, sensed=False)))
    _run(v, 5.0)
    assert v.pack.current_a - v.pack.measured_current_a == pytest.approx(5.0, abs=1e-6)


def test_same_seed_same_flight(make_vehicle: VehicleFactory) -> None:
    """Two vehicles with one seed (gusts on) end in exactly the same state."""
    a, b = make_vehicle(seed=3, gust_sigma_m_s=0.3), make_vehicle(seed=3, gust_sigma_m_s=0.3)
    for v in (a, b):
        airborne_at(v)
        v.reposition(40.0, 150.0, 30.0)
        _run(v, 20.0)
    assert a.position_enu_m == b.position_enu_m and a.pack.voltage_v == b.pack.voltage_v
    assert math.isfinite(a.pack.voltage_v)
