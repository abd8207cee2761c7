"""The scenario's original mission as the vehicle stores it (what --autostart uploads to itself)."""

from __future__ import annotations

from missions.items import Flavour, ItemRow, mission_to_rows
from missions.plan_items import original_mission
from missions.scenario import Scenario


def original_rows(scenario: Scenario, flavour: Flavour | str = Flavour.PX4) -> tuple[ItemRow, ...]:
    """The rows of ``missions.plan_items.original_mission`` in the flavour's storage."""
    return tuple(mission_to_rows(original_mission(scenario).mission, flavour))
