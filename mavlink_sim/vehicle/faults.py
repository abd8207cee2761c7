"""The scenario's fault, applied at its onset: what it does to the pack and to flight.

- cell_loss: ``magnitude`` series groups bypassed (series) or cells disconnected (parallel),
  starting with group 0 / cell 0 of group 0.
- parasitic_load: ``magnitude`` amperes drawn from the pack, seen by the current sensor or not.
- speed_loss: a damaged propulsion unit. Cruise and top speed drop to ``1 - magnitude`` of
  nominal, and the healthy motors work harder: an extra constant power of
  ``SPEED_LOSS_POWER_SHARE * magnitude`` times the still-air hover power (20 % speed loss, about
  +19 W). It is an ``extra_power_w`` in the shared model's FlightCondition terms.
"""

from __future__ import annotations

from dataclasses import dataclass

from missions.performance import FlightCondition, PerformanceParams, hover_power_w
from missions.scenario import Fault, FaultType
from mavlink_sim.battery import (
    PackState,
    ParallelCellLoss,
    ParasiticLoad,
    SeriesCellLoss,
    apply_fault,
)

SPEED_LOSS_POWER_SHARE = 0.5


@dataclass(frozen=True, slots=True, kw_only=True)
class FlightPenalty:
    """What a fault does to flight, outside the pack."""

    speed_factor: float = 1.0
    extra_power_w: float = 0.0


def apply_to_pack(pack: PackState, fault: Fault) -> PackState:
    n = max(int(round(fault.magnitude)), 0)
    if fault.type is FaultType.CELL_LOSS:
        if fault.arrangement == "parallel":
            cells = min(n, pack.spec.parallel_cells - 1)
            for c in range(cells):
                pack = apply_fault(pack, ParallelCellLoss(group=0, cell=c))
        else:
            for g in range(min(n, pack.spec.series_cells - 1)):
                pack = apply_fault(pack, SeriesCellLoss(group=g))
        return pack
    if fault.type is FaultType.PARASITIC_LOAD:
        return apply_fault(pack, ParasiticLoad(current_a=fault.magnitude, sensed=fault.sensed))
    return pack


def flight_penalty(fault: Fault, params: PerformanceParams) -> FlightPenalty:
    if fault.type is not FaultType.SPEED_LOSS:
        return FlightPenalty()
    loss = min(max(fault.magnitude, 0.0), 0.9)
    still_hover = hover_power_w(params, FlightCondition())
    return FlightPenalty(speed_factor=1.0 - loss,
                         extra_power_w=SPEED_LOSS_POWER_SHARE * loss * still_hover)


def describe(fault: Fault) -> str:
    if fault.type is FaultType.CELL_LOSS:
        return f"{fault.arrangement} cell loss x{fault.magnitude:g}"
    if fault.type is FaultType.PARASITIC_LOAD:
        seen = "sensed" if fault.sensed else "unsensed"
        return f"parasitic load {fault.magnitude:g} A ({seen})"
    return f"speed loss {fault.magnitude:.0%}"
