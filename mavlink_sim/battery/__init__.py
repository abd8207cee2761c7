"""Battery truth for the simulator: an aged, faultable S x P pack of progpy-equivalent cells."""

from __future__ import annotations

from mavlink_sim.battery.aging import AgingParams as AgingParams
from mavlink_sim.battery.cell import CellParams as CellParams
from mavlink_sim.battery.endurance import Endurance as Endurance
from mavlink_sim.battery.endurance import endurance as endurance
from mavlink_sim.battery.faults import Fault as Fault
from mavlink_sim.battery.faults import ParallelCellLoss as ParallelCellLoss
from mavlink_sim.battery.faults import ParasiticLoad as ParasiticLoad
from mavlink_sim.battery.faults import SeriesCellLoss as SeriesCellLoss
from mavlink_sim.battery.faults import apply_fault as apply_fault
from mavlink_sim.battery.pack import PackSpec as PackSpec
from mavlink_sim.battery.pack import PackState as PackState
from mavlink_sim.battery.pack import new_pack as new_pack
from mavlink_sim.battery.step import step as step
