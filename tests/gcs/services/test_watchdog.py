"""Vehicles tracked by sysid from heartbeats; lost once the heartbeat stops."""

from __future__ import annotations

from gcs.services.vehicles import VehicleRegistry
from missions.items import Flavour
from missions.mavlink.identity import AGENT_COMPONENT_ID


def _beat(reg: VehicleRegistry, sysid: int, now_s: float, *, autopilot: int = 12,
          compid: int = 1, vtype: int = 2) -> object:
    return reg.on_heartbeat(system_id=sysid, component_id=compid, autopilot=autopilot,
                            vehicle_type=vtype, base_mode=128, custom_mode=0, link="l",
                            now_s=now_s)


def test_several_vehicles_by_sysid_with_their_flavour() -> None:
    """PX4 and ArduPilot autopilots side by side."""
    reg = VehicleRegistry()
    assert _beat(reg, 1, 0.0) is not None
    assert _beat(reg, 2, 0.0, autopilot=3) is not None
    assert [(v.system_id, v.flavour) for v in reg.all()] == [(1, Flavour.PX4),
                                                              (2, Flavour.ARDUPILOT)]


def test_a_companion_alone_is_not_a_vehicle_and_gcs_are_ignored() -> None:
    """The agent (autopilot INVALID) or another GCS does not create a vehicle."""
    reg = VehicleRegistry()
    assert _beat(reg, 1, 0.0, autopilot=8, compid=AGENT_COMPONENT_ID, vtype=18) is None
    assert _beat(reg, 9, 0.0, vtype=6) is None
    assert reg.all() == []


def test_lost_after_timeout_reported_once_and_back_on_the_next_heartbeat() -> None:
    """Silence beyond timeout_s: lost once; a heartbeat revives it."""
    reg = VehicleRegistry(timeout_s=3.0)
    _beat(reg, 1, 0.0)
    assert reg.newly_lost(2.9) == [] and reg.alive(1, 2.9)
    assert [v.system_id for v in reg.newly_lost(3.5)] == [1]
    assert reg.newly_lost(4.0) == [] and not reg.alive(1, 4.0)
    _beat(reg, 1, 5.0)
    assert reg.alive(1, 5.0) and not reg.get(1).lost  # type: ignore[union-attr]
