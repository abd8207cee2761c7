"""The loopback vehicle: physics, battery truth, faults, its MAVLink endpoints and router.

In-process use (campaigns, tests) needs no sockets::

    from mavlink_sim import run_headless
    run = run_headless(load_scenario("default"), seed=0)
    run.outcome.result  # Result.FAILED: the Figure 4 (left) flight
"""

from __future__ import annotations

from mavlink_sim.headless import HeadlessRun as HeadlessRun
from mavlink_sim.headless import autostart as autostart
from mavlink_sim.headless import fly as fly
from mavlink_sim.headless import new_vehicle as new_vehicle
from mavlink_sim.headless import run_headless as run_headless
from mavlink_sim.vehicle import CommandResult as CommandResult
from mavlink_sim.vehicle import SimVehicle as SimVehicle
from mavlink_sim.vehicle_records import Event as Event
from mavlink_sim.vehicle_records import FlightMode as FlightMode
from mavlink_sim.vehicle_records import Outcome as Outcome
from mavlink_sim.vehicle_records import Result as Result
from mavlink_sim.vehicle_records import Snapshot as Snapshot
from mavlink_sim.vehicle_world import World as World
from mavlink_sim.vehicle_world import world_for as world_for
