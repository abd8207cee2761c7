"""The auxiliary model against the pre-departure leg budgets."""

from __future__ import annotations

import pytest

from mavlink_sim.plan import original_rows
from missions.loader import load_scenario
from missions.performance import PLANNER_ESTIMATE, FlightCondition
from onboard.estimators.auxiliary import AuxiliaryEstimator
from onboard.link.mission import VehicleMission, vehicle_mission
from onboard.telemetry import Home, TelemetrySample


@pytest.fixture(scope="module")
def mission() -> VehicleMission:
    """The default scenario's original mission as the agent sees it once downloaded."""
    scenario = load_scenario("default")
    o = scenario.environment.origin
    home = Home(lat_deg=o.lat_deg, lon_deg=o.lon_deg, alt_amsl_m=o.alt_amsl_m)
    return vehicle_mission(original_rows(scenario), home, PLANNER_ESTIMATE, flavour="px4")


def _sample(mission: VehicleMission, seq: int = 0) -> TelemetrySample:
    return TelemetrySample(time_s=0.0, voltage_v=15.0, cell_voltages_v=(3.8,) * 4, current_a=1.0,
                           position_enu_m=mission.launch_enu_m, velocity_enu_m_s=(0.0, 0.0, 0.0),
                           mode="MISSION", mission_seq=seq)


def test_start_of_mission_matches_the_budgets(mission: VehicleMission) -> None:
    """At launch, in the calm air the budgets assume, the remaining time and energy equal the
    budgets' sums."""
    aux = AuxiliaryEstimator(items=mission.items, launch_enu_m=mission.launch_enu_m,
                             params=PLANNER_ESTIMATE, budgets=mission.budgets)
    rest = aux.update(_sample(mission), 0.0, condition=FlightCondition())
    assert rest.flight_time_s == pytest.approx(rest.budget_time_s, rel=1e-6)
    assert rest.energy_wh == pytest.approx(rest.budget_energy_wh, rel=0.01)
    assert rest.profile.energy_wh(rest.flight_time_s) == pytest.approx(rest.energy_wh, rel=1e-6)


def test_speed_loss_lengthens_the_rest(mission: VehicleMission) -> None:
    """A speed factor below 1 adds travel time (dwells unchanged)."""
    aux = AuxiliaryEstimator(items=mission.items, launch_enu_m=mission.launch_enu_m,
                             params=PLANNER_ESTIMATE)
    normal = aux.update(_sample(mission), 0.0, condition=FlightCondition())
    slow = aux.update(_sample(mission), 0.0, condition=FlightCondition(speed_factor=0.5))
    assert slow.flight_time_s > normal.flight_time_s + 100.0


def test_a_landing_is_costed_as_transit_at_altitude_then_descent() -> None:
    """A landing leg is flown at cruise speed at altitude (into the wind here), then straight
    down: its transit shows in the profile at the headwind cruise power, not blended away."""
    from missions.performance import FlightCondition, hover_power_w, level_power_w
    from onboard.estimators.auxiliary import MissionItemPlan
    items = (MissionItemPlan(position_enu_m=(120.0, 0.0, 0.0), lands=True),)
    aux = AuxiliaryEstimator(items=items, launch_enu_m=(120.0, 0.0, 0.0), params=PLANNER_ESTIMATE)
    here = TelemetrySample(time_s=0.0, voltage_v=15.0, cell_voltages_v=(3.8,) * 4, current_a=1.0,
                           position_enu_m=(0.0, 0.0, 30.0), velocity_enu_m_s=(0.0, 0.0, 0.0),
                           mode="MISSION", mission_seq=0)
    headwind = FlightCondition(wind_east_m_s=-4.0)
    rest = aux.update(here, 0.0, condition=headwind)
    pieces = [(d, p) for d, p in zip(rest.profile.durations_s, rest.profile.power_w, strict=True)
              if d > 0]
    cruise_s, descent_s = 120.0 / 6.0, 30.0 / PLANNER_ESTIMATE.descent_speed_m_s
    assert pieces == [
        (pytest.approx(cruise_s), pytest.approx(float(level_power_w(10.0, PLANNER_ESTIMATE)))),
        (pytest.approx(descent_s), pytest.approx(hover_power_w(PLANNER_ESTIMATE, headwind))),
    ]
