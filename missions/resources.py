"""Distance, flight time and energy: the three resources a plan consumes and a vehicle has."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, slots=True, kw_only=True)
class Resources:
    """Distance, flight time and energy: the three resources a plan consumes."""

    distance_m: float
    time_s: float
    energy_wh: float

    def as_array(self) -> NDArray[np.float64]:
        return np.array([self.distance_m, self.time_s, self.energy_wh], dtype=np.float64)

    @classmethod
    def from_array(cls, values: NDArray[np.float64] | list[float]) -> Resources:
        d, t, e = (float(v) for v in values)
        return cls(distance_m=d, time_s=t, energy_wh=e)

    def within(self, limits: Resources, *, tol: float = 1e-9) -> bool:
        return bool(np.all(self.as_array() <= limits.as_array() * (1 + tol) + tol))

    def to_json(self) -> dict[str, float]:
        return {"distance_m": self.distance_m, "time_s": self.time_s, "energy_wh": self.energy_wh}
