"""LEG_BUDGETS chunks -> the per-leg budgets of one mission (pure).

Chunks of one mission (keyed by its CRC32) may arrive in any order and more than once; every
chunk is answered with LEG_BUDGETS_ACK naming the first leg still missing, so the GCS resends
from there. A chunk for another mission starts over.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from onboard.estimators.auxiliary import LegBudget


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionBudgets:
    mission_crc32: int
    legs: tuple[LegBudget, ...]
    margin_frac: float


@dataclass(frozen=True, slots=True, kw_only=True)
class BudgetsAck:
    mission_crc32: int
    total_legs: int
    next_leg_index: int


class BudgetsAssembler:
    def __init__(self) -> None:
        self._crc: int | None = None
        self._legs: list[LegBudget | None] = []
        self._margin = math.nan
        self.complete: MissionBudgets | None = None

    def on_chunk(self, msg: Any) -> tuple[BudgetsAck, MissionBudgets | None]:
        """The ACK to send, and the budgets when this chunk completed them (None otherwise)."""
        crc, total = int(msg.mission_crc32), int(msg.total_legs)
        if crc != self._crc or total != len(self._legs):
            self._crc, self._legs = crc, [None] * total
        self._margin = float(msg.margin)
        start, count = int(msg.leg_index_start), min(int(msg.count), 20)
        times, energies = list(msg.time_s), list(msg.energy_wh)
        for k in range(count):
            if 0 <= start + k < total:
                self._legs[start + k] = LegBudget(time_s=float(times[k]),
                                                  energy_wh=float(energies[k]))
        missing = next((k for k, leg in enumerate(self._legs) if leg is None), total)
        ack = BudgetsAck(mission_crc32=crc, total_legs=total, next_leg_index=missing)
        done: MissionBudgets | None = None
        if missing == total and (self.complete is None or self.complete.mission_crc32 != crc):
            done = MissionBudgets(mission_crc32=crc,
                                  legs=tuple(leg for leg in self._legs if leg is not None),
                                  margin_frac=self._margin)
            self.complete = done
        return ack, done
