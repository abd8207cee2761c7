"""The scenario's original mission as the vehicle stores it (what --autostart uploads to itself)."""

from __future__ import annotations

from missions.items import Flavour, ItemRow, mission_to_rows
from missions.plan_items import plan_to_mission
from missions.scenario import Scenario
from missions.trajectory import original_nodes, original_route_ids


def original_rows(scenario: Scenario, flavour: Flavour | str = Flavour.PX4) -> tuple[ItemRow, ...]:
    """Take off, the trajectory's waypoints with their dwell and the bends between, land at base."""
    env = scenario.environment
    planned = plan_to_mission(env=env, nodes=original_nodes(scenario),
                              route_ids=original_route_ids(scenario),
                              default_dwell_s=scenario.replanning.dwell_s, takeoff=True)
    return tuple(mission_to_rows(planned.mission, flavour))
