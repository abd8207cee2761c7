"""The loopback vehicle: physics, battery truth, faults, its MAVLink endpoints and router.

In-process use (campaigns, tests) needs no sockets::

    from mavlink_sim import run_headless
    run = run_headless(load_scenario("default"), seed=0)
    run.outcome.result  # Result.FAILED: the Figure 4 (left) flight

The names below load on first use (PEP 562), so ``mavlink-sim --help``, which imports this
package first, does not pay for the physics, the battery and numpy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from mavlink_sim.headless import HeadlessRun as HeadlessRun
    from mavlink_sim.headless import autostart as autostart
    from mavlink_sim.headless import fly as fly
    from mavlink_sim.headless import new_vehicle as new_vehicle
    from mavlink_sim.headless import run_headless as run_headless
    from mavlink_sim.vehicle.model import CommandResult as CommandResult
    from mavlink_sim.vehicle.model import SimVehicle as SimVehicle
    from mavlink_sim.vehicle.records import Event as Event
    from mavlink_sim.vehicle.records import FlightMode as FlightMode
    from mavlink_sim.vehicle.records import Outcome as Outcome
    from mavlink_sim.vehicle.records import Result as Result
    from mavlink_sim.vehicle.records import Snapshot as Snapshot
    from mavlink_sim.vehicle.world import World as World
    from mavlink_sim.vehicle.world import world_for as world_for

_EXPORTS = {
    "HeadlessRun": "mavlink_sim.headless", "autostart": "mavlink_sim.headless",
    "fly": "mavlink_sim.headless", "new_vehicle": "mavlink_sim.headless",
    "run_headless": "mavlink_sim.headless",
    "CommandResult": "mavlink_sim.vehicle.model", "SimVehicle": "mavlink_sim.vehicle.model",
    "Event": "mavlink_sim.vehicle.records", "FlightMode": "mavlink_sim.vehicle.records",
    "Outcome": "mavlink_sim.vehicle.records", "Result": "mavlink_sim.vehicle.records",
    "Snapshot": "mavlink_sim.vehicle.records",
    "World": "mavlink_sim.vehicle.world", "world_for": "mavlink_sim.vehicle.world",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'mavlink_sim' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once loaded, a plain attribute
    return value
