"""MAVLink telemetry -> TelemetrySample (pure: messages in, samples out, no sockets).

The vehicle clock is the latest ``time_boot_ms`` seen (SYSTEM_TIME, GLOBAL_POSITION_INT, ...).
One sample is made per BATTERY_STATUS, with the latest position, velocity, airspeed, mode and
mission seq (an autopilot that measures no current gives samples whose current is NaN and not
sensed; the health monitor models it). Positions are ENU about home (HOME_POSITION), up being
the height above home, the frame mission items with relative altitudes use; no sample is made
before home is known.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

from onboard.link.modes import Autopilot, Mode, autopilot_of, decode_mode
from onboard.telemetry import Home, TelemetrySample

UINT16_MAX = 65535
AUTOPILOT_COMPONENT = 1
_TIMED = frozenset({"SYSTEM_TIME", "GLOBAL_POSITION_INT", "LOCAL_POSITION_NED", "ATTITUDE"})
# A vehicle clock that jumps (a reboot, or one corrupt frame) is believed only when the next
# timed message agrees with the jump; a single frame must not move the clock for good.
CLOCK_JUMP_S = 30.0
CLOCK_CONFIRM_S = 5.0


def _valid_lat_lon(lat_deg: float, lon_deg: float) -> bool:
    return -90.0 <= lat_deg <= 90.0 and -180.0 <= lon_deg <= 180.0


class VehicleClock:
    """The latest time_boot_ms in seconds, ignoring a lone jump of more than CLOCK_JUMP_S."""

    def __init__(self) -> None:
        self.time_s = math.nan
        self._pending_s = math.nan
        self.rejected = 0

    def observe(self, time_s: float) -> bool:
        """True when the clock moved; a jump waits for a second message that agrees."""
        if not math.isfinite(self.time_s) or abs(time_s - self.time_s) <= CLOCK_JUMP_S:
            self.time_s, self._pending_s = time_s, math.nan
            return True
        if math.isfinite(self._pending_s) and abs(time_s - self._pending_s) <= CLOCK_CONFIRM_S:
            self.time_s, self._pending_s = time_s, math.nan
            return True
        self._pending_s = time_s
        self.rejected += 1
        return False


def cell_voltages_v(msg: Any) -> tuple[float, ...]:
    """The voltages a BATTERY_STATUS reports (voltages[] then voltages_ext[]): one per series
    group, or one for the whole pack."""
    raw = [v for v in list(msg.voltages) if v != UINT16_MAX]
    ext = [v for v in list(getattr(msg, "voltages_ext", []) or []) if v not in (0, UINT16_MAX)]
    return tuple(v / 1000.0 for v in raw + (ext if len(raw) == 10 else []))


# A pack-only reading more than half a series group's share below the pack PACK_REFERENCE_S
# before, and explained by one group fewer (that many groups at no less than the reference's
# per-group voltage, nor more than PACK_HIGH_FRAC above it), is a shorted group: a load change
# moves a group by a few per cent, a lost group of four moves the even split by a quarter.
PACK_REFERENCE_S = 5.0
PACK_LOW_FRAC = 0.06
PACK_HIGH_FRAC = 0.25
PACK_MATCH_SAMPLES = 2
# A reading between a quarter and a half of a group's share below the reference is withheld, at
# most PACK_HOLD_SAMPLES in a row: the start of a lost group through the autopilot's voltage
# filter, or a sag, which the next reading tells apart. Fed to the filter as four groups, it
# would read as charge lost from every group, which the rewind to the fault's onset does not undo.
PACK_HOLD_SAMPLES = 2


class PackSplit:
    """Per-group voltages from an autopilot that reports only the pack (PX4 without per-cell
    sensing, ArduPilot): an even split over the live groups, so the filter keeps its shape.

    A series cell loss drops such a pack by one group's voltage at once (an autopilot's voltage
    filter spreads the step over a second or two). From the first reading past half a group's
    drop that one live group fewer explains, the last live group is reported at 0 V (which group
    shorted cannot be told from the pack; the agent's series test needs a group reading zero,
    and the estimate only needs how many are left); ``PACK_MATCH_SAMPLES`` such readings in a
    row make it final, a reading that breaks the run before then restores the group.
    """

    def __init__(self, series_cells: int) -> None:
        self.live = series_cells
        self._series = series_cells
        self._history: deque[tuple[float, float]] = deque()  # (time_s, volts per live group)
        self._matches = 0
        self._reference_at_drop = math.nan
        self._held = 0

    def split(self, pack_v: float, time_s: float) -> tuple[float, ...] | None:
        """The per-group voltages, or None for a reading withheld (see PACK_HOLD_SAMPLES)."""
        reference = self._reference_at_drop if self._matches else self._reference_v(time_s)
        sagging = not self._matches and reference is not None and \
            reference * (self.live - 0.5) < pack_v < reference * (self.live - 0.25)
        if not sagging:
            self._held = 0
        elif self._held < PACK_HOLD_SAMPLES:
            self._held += 1
            return None
        if reference is not None and math.isfinite(reference) and \
                self._lost_one(pack_v, reference, self.live + (1 if self._matches else 0)):
            if not self._matches:
                self.live -= 1
                self._reference_at_drop = reference
            self._matches += 1
            if self._matches >= PACK_MATCH_SAMPLES:
                self._matches = 0
                self._history.clear()
        elif self._matches:
            self.live += 1  # not a lost group after all
            self._matches = 0
        per_group = pack_v / self.live
        if not self._matches:
            self._history.append((time_s, per_group))
        return (per_group,) * self.live + (0.0,) * (self._series - self.live)

    @staticmethod
    def _lost_one(pack_v: float, reference_v: float, live: int) -> bool:
        fewer = live - 1
        if fewer < 1 or pack_v > reference_v * (live - 0.5):
            return False
        per_group = pack_v / fewer
        return reference_v * (1 - PACK_LOW_FRAC) <= per_group <= reference_v * (1 + PACK_HIGH_FRAC)

    def _reference_v(self, time_s: float) -> float | None:
        """The newest per-group voltage at least PACK_REFERENCE_S old (older ones dropped)."""
        if self._history and self._history[0][0] > time_s:
            self._history.clear()  # the clock went back (a reboot)
        while len(self._history) > 1 and time_s - self._history[1][0] >= PACK_REFERENCE_S:
            self._history.popleft()
        if self._history and time_s - self._history[0][0] >= PACK_REFERENCE_S:
            return self._history[0][1]
        return None


class TelemetryAssembler:
    """Feed every message of the vehicle's autopilot to ``on_message``; it returns samples."""

    def __init__(self, *, system_id: int, series_cells: int) -> None:
        self.system_id = system_id
        self._series = series_cells
        self._pack = PackSplit(series_cells)
        self.autopilot: Autopilot | None = None
        self.home: Home | None = None
        self.mode = Mode.MANUAL
        self.armed = False
        self._clock = VehicleClock()
        self.refused = 0  # frames whose fields are out of range (counted, never applied)
        self.mission_seq = -1
        self.mission_total = -1
        self._lat_lon_up: tuple[float, float, float] | None = None
        self._velocity_enu: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._airspeed = math.nan
        self._sys_current_a = math.nan
        self._last_sample_s = -math.inf

    @property
    def time_s(self) -> float:
        return self._clock.time_s

    @property
    def ready(self) -> bool:
        return self.autopilot is not None and self.home is not None and math.isfinite(self.time_s)

    def on_message(self, msg: Any) -> TelemetrySample | None:
        if msg.get_srcSystem() != self.system_id:
            return None
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.get_srcComponent() == AUTOPILOT_COMPONENT:
                self.autopilot = autopilot_of(int(msg.autopilot))
                self.mode = decode_mode(int(msg.custom_mode), self.autopilot)
                self.armed = bool(int(msg.base_mode) & 128)
            return None
        if kind in _TIMED:
            previous_s = self._clock.time_s
            if not self._clock.observe(int(msg.time_boot_ms) / 1000.0):
                return None  # a lone clock jump: the rest of this frame is not trusted either
            if self._clock.time_s < previous_s - CLOCK_JUMP_S:
                self._last_sample_s = -math.inf  # the vehicle rebooted: its clock restarts
        if kind == "GLOBAL_POSITION_INT":
            if not _valid_lat_lon(msg.lat / 1e7, msg.lon / 1e7):
                self.refused += 1
                return None
            self._lat_lon_up = (msg.lat / 1e7, msg.lon / 1e7, msg.relative_alt / 1000.0)
            self._velocity_enu = (msg.vy / 100.0, msg.vx / 100.0, -msg.vz / 100.0)
        elif kind == "HOME_POSITION":
            if not _valid_lat_lon(msg.latitude / 1e7, msg.longitude / 1e7):
                self.refused += 1
                return None
            self.home = Home(lat_deg=msg.latitude / 1e7, lon_deg=msg.longitude / 1e7,
                             alt_amsl_m=msg.altitude / 1000.0)
        elif kind == "VFR_HUD":
            self._airspeed = float(msg.airspeed)
        elif kind == "MISSION_CURRENT":
            self.mission_seq = int(msg.seq)
            total = int(getattr(msg, "total", UINT16_MAX))
            self.mission_total = 0 if total == UINT16_MAX else total
        elif kind == "SYS_STATUS":
            self._sys_current_a = msg.current_battery / 100.0 if msg.current_battery >= 0 \
                else math.nan
        elif kind == "BATTERY_STATUS":
            return self._sample(msg)
        return None

    def _sample(self, msg: Any) -> TelemetrySample | None:
        if not self.ready or self._lat_lon_up is None or self.home is None:
            return None
        if self.time_s <= self._last_sample_s:
            return None  # a repeat at the same vehicle instant says nothing new
        current = msg.current_battery / 100.0 if msg.current_battery >= 0 else self._sys_current_a
        cells = cell_voltages_v(msg)
        if not cells:
            return None
        if len(cells) == 1 and self._series > 1:
            split = self._pack.split(cells[0], self.time_s)
            if split is None:
                return None
            cells = split
        consumed = msg.current_consumed / 1000.0 if msg.current_consumed >= 0 else math.nan
        self._last_sample_s = self.time_s
        return TelemetrySample(
            time_s=self.time_s, voltage_v=sum(cells), cell_voltages_v=cells, current_a=current,
            current_sensed=math.isfinite(current),
            consumed_ah=consumed, position_enu_m=self.home.to_enu(*self._lat_lon_up),
            velocity_enu_m_s=self._velocity_enu, airspeed_m_s=self._airspeed,
            mode=str(self.mode), mission_seq=self.mission_seq,
        )
