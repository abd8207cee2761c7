"""The vehicle clock against wall time: ``speedup`` times faster, real time while holding.

A sped-up simulator drops to real time while the vehicle hovers in HOLD, so the
planning latency a GCS spends in wall time costs the same hover energy at any speed-up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True, kw_only=True)
class SimClock:
    speedup: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speedup) and 0.01 <= self.speedup <= 10000.0):
            raise ValueError(f"speedup must be in 0.01..10000, got {self.speedup!r}")

    def vehicle_dt_s(self, wall_dt_s: float, *, holding: bool) -> float:
        return wall_dt_s * (1.0 if holding else self.speedup)
