"""What the agent needs of a vehicle link (no pymavlink here: the agent and its tests use this).

The pymavlink implementation is ``onboard.link.vehicle.MavlinkVehicleLink``; tests may pass any
object with this shape. Wall time times the protocol (ACK waits, retries, resends); the samples
carry vehicle time.
"""

from __future__ import annotations

import math

from collections.abc import AsyncIterator
from dataclasses import dataclass
from typing import Protocol

from missions.items import ItemRow
from missions.mavlink.replan import ReplanRequest, ReplanStatus
from missions.mavlink.statustext import OperatorText
from onboard.link.budgets import MissionBudgets
from onboard.link.modes import Autopilot, Mode
from onboard.telemetry import Home, TelemetrySample


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionChanged:
    """The vehicle reports a mission of another size than the one the agent holds."""

    count: int


LinkEvent = ReplanStatus | MissionBudgets | MissionChanged


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleState:
    """What the link knows of the vehicle right now (from its heartbeat and MISSION_CURRENT)."""

    autopilot: Autopilot | None
    mode: Mode
    armed: bool
    time_s: float  # vehicle clock
    mission_seq: int
    mission_total: int
    # The smoothed round trip of REPLAN_REQUEST to its first REPLAN_STATUS; once the GCS has
    # answered but before the first measurement, the initial retransmission timeout (nan: no
    # answer yet).
    gcs_round_trip_s: float = math.nan


class VehicleLink(Protocol):
    @property
    def home(self) -> Home | None: ...

    def state(self) -> VehicleState: ...

    async def run(self) -> None:
        """Receive, heartbeat and resend until cancelled."""

    async def wait_ready(self, timeout_s: float) -> None:
        """Until the vehicle's autopilot, its clock and home are known (LinkError on timeout)."""

    def samples(self) -> AsyncIterator[TelemetrySample]: ...

    def events(self) -> AsyncIterator[LinkEvent]: ...

    async def download_mission(self) -> tuple[ItemRow, ...]:
        """The vehicle's mission rows (LinkError when the transfer fails)."""

    async def set_mode(self, mode: Mode) -> None:
        """DO_SET_MODE until ACCEPTED (LinkError when refused or unanswered)."""

    async def set_current(self, seq: int) -> None: ...

    def request_replan(self, request: ReplanRequest) -> None:
        """Send now, again after each retransmission timeout until a REPLAN_STATUS for it
        arrives, and again whenever its statuses stop before a final one."""

    def cancel_request(self) -> None: ...

    def send_statustext(self, text: OperatorText) -> None:
        """One STATUSTEXT for the operator, to every ground station (fire and forget)."""
