"""The replan values' enum numbers are the dialect's."""

from __future__ import annotations

import pytest

from missions.mavlink import uav_replan_dialect as d
from missions.mavlink.replan import FAULT_TYPES, ReplanFault, ReplanReason, ReplanState


@pytest.mark.parametrize(("enum", "dialect_enum"), [
    (ReplanFault, "UAV_REPLAN_FAULT_TYPE"),
    (ReplanState, "UAV_REPLAN_STATE"),
    (ReplanReason, "UAV_REPLAN_REASON"),
])
def test_each_member_has_the_dialects_number_and_none_is_missing(
        enum: type, dialect_enum: str) -> None:
    entries = {entry.name: value for value, entry in d.enums[dialect_enum].items()
               if not entry.name.endswith("_ENUM_END")}
    prefix = {"UAV_REPLAN_FAULT_TYPE": "UAV_REPLAN_FAULT_"}.get(dialect_enum, f"{dialect_enum}_")
    ours = {f"{prefix}{member.name}": int(member) for member in enum}
    assert ours == entries


def test_fault_types_are_every_fault_the_dialect_defines() -> None:
    assert frozenset(range(d.UAV_REPLAN_FAULT_TYPE_ENUM_END)) == FAULT_TYPES
