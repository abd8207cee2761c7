"""The telemetry the agent needs, asked for with MAV_CMD_SET_MESSAGE_INTERVAL (pure, wall time).

ArduPilot sends nothing on a link until asked, and PX4's onboard link streams a set chosen for
another purpose, so the agent asks for each message it needs at the rate it needs, and asks
again for any that has been silent for ``SILENT_S`` (a rebooted autopilot forgets the request;
a lost COMMAND_LONG is simply repeated). Both autopilots take SET_MESSAGE_INTERVAL per link.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

# MAVLink message ids (common.xml) and the rate the health monitor wants, in Hz of vehicle time.
WANTED_HZ: Mapping[str, tuple[int, float]] = {
    "SYS_STATUS": (1, 1.0),
    "SYSTEM_TIME": (2, 1.0),
    "GLOBAL_POSITION_INT": (33, 5.0),
    "MISSION_CURRENT": (42, 1.0),
    "VFR_HUD": (74, 2.0),
    "BATTERY_STATUS": (147, 1.0),
    "HOME_POSITION": (242, 0.5),
}
SILENT_S = 5.0
RETRY_S = 2.0


@dataclass(frozen=True, slots=True, kw_only=True)
class IntervalRequest:
    message_id: int
    interval_us: float


class StreamRequests:
    """``seen(kind, now_s)`` for each message from the autopilot; ``due(now_s)`` says what to
    ask for (each at most once per RETRY_S)."""

    def __init__(self, wanted: Mapping[str, tuple[int, float]] = WANTED_HZ) -> None:
        self._wanted = dict(wanted)
        self._last_seen_s: dict[str, float] = {}
        self._last_asked_s: dict[str, float] = {kind: -math.inf for kind in self._wanted}

    def seen(self, kind: str, now_s: float) -> None:
        if kind in self._wanted:
            self._last_seen_s[kind] = now_s

    def silent(self, now_s: float) -> tuple[str, ...]:
        return tuple(kind for kind in self._wanted
                     if now_s - self._last_seen_s.get(kind, -math.inf) > SILENT_S)

    def due(self, now_s: float) -> list[IntervalRequest]:
        out = []
        for kind in self.silent(now_s):
            if now_s - self._last_asked_s[kind] >= RETRY_S:
                self._last_asked_s[kind] = now_s
                msg_id, hz = self._wanted[kind]
                out.append(IntervalRequest(message_id=msg_id, interval_us=1e6 / hz))
        return out
