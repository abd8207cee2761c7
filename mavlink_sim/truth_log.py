"""The truth log: JSON lines of what really happened (position, true SOC, power, mode, events).

One line every ``period_s`` of vehicle time and one per batch of events; the outcome record
closes the file. Written through a buffered text stream; ``close()`` flushes it.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import TextIO

from mavlink_sim.vehicle.model import SimVehicle
from mavlink_sim.vehicle.records import Event, Outcome


def _num(value: float, digits: int) -> float | None:
    return round(value, digits) if math.isfinite(value) else None


def state_record(vehicle: SimVehicle, events: Sequence[Event] = ()) -> dict[str, object]:
    s = vehicle.snapshot()
    return {
        "t_s": _num(s.time_s, 3), "flight_s": _num(vehicle.flight_time_s, 3),
        "east_m": _num(s.east_m, 3), "north_m": _num(s.north_m, 3), "up_m": _num(s.up_m, 3),
        "lat_deg": _num(s.lat_deg, 8), "lon_deg": _num(s.lon_deg, 8),
        "alt_rel_m": _num(s.alt_rel_m, 3), "speed_m_s": _num(math.hypot(s.v_east_m_s,
                                                                     s.v_north_m_s), 3),
        "soc": _num(s.true_soc, 5), "voltage_v": _num(s.voltage_v, 4),
        "current_a": _num(vehicle.pack.current_a, 4), "power_w": _num(s.true_power_w, 2),
        "energy_wh": _num(vehicle.pack.energy_drawn_wh, 4), "mode": s.mode.value,
        "armed": s.armed, "seq": s.mission_seq,
        "events": [{"kind": e.kind, "text": e.text, "seq": e.seq} for e in events],
    }


class TruthLog:
    def __init__(self, stream: TextIO | None, *, period_s: float = 1.0) -> None:
        if not (math.isfinite(period_s) and period_s > 0):
            raise ValueError(f"period_s must be > 0, got {period_s!r}")
        self._stream = stream
        self._period_s = period_s
        self._next_s = -math.inf
        self.lines = 0

    def observe(self, vehicle: SimVehicle, events: Sequence[Event] = ()) -> None:
        if self._stream is None:
            return
        if not events and vehicle.time_s < self._next_s:
            return
        if vehicle.time_s >= self._next_s:
            self._next_s = vehicle.time_s + self._period_s
        self._write(state_record(vehicle, events))

    def write_outcome(self, outcome: Outcome) -> None:
        if self._stream is not None:
            self._write({"outcome": outcome.as_json()})

    def _write(self, record: dict[str, object]) -> None:
        assert self._stream is not None
        self._stream.write(json.dumps(record, allow_nan=False) + "\n")
        self.lines += 1

    def close(self) -> None:
        if self._stream is not None:
            self._stream.flush()
            self._stream.close()
            self._stream = None
