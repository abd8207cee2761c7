"""Battery truth for the simulator: an aged, faultable S x P pack of progpy-equivalent cells."""

from __future__ import annotations

from mavlink_sim.battery.aging import AgingParams as AgingParams
from mavlink_sim.battery.cell import CellParams as CellParams
from mavlink_sim.battery.pack import PackSpec as PackSpec
from mavlink_sim.battery.pack import PackState as PackState
from mavlink_sim.battery.pack import new_pack as new_pack
from mavlink_sim.battery.step import step as step
