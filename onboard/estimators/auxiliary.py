"""The auxiliary model: time and energy of each remaining leg under the estimated conditions.

Leg ``k`` ends at mission item ``k`` (as LEG_BUDGETS counts them): the flight from item ``k-1``
(from the launch point for ``k = 0``) plus the dwell at item ``k``. The current leg is costed
from where the vehicle is, with whatever of its dwell is left. Power comes from the shared
performance model under the estimated wind and speed factor, scaled by how far the measured
power has been running above the model (``power_scale``), plus any parasitic draw.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from missions.performance import (
    FlightCondition, PerformanceParams, hover_power_w, segment_resources,
)
from onboard.estimators.rul import PowerProfile
from onboard.telemetry import TelemetrySample

Array = NDArray[np.float64]
ARRIVED_M = 3.0
CRUISE_GATE_M = 5.0


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionItemPlan:
    """What the auxiliary model needs of one mission item: where it is and how long to hold.

    ``lands``: the item is a landing (NAV_LAND), which the vehicle flies as the autopilot does:
    to the point at the altitude it is at, then straight down. Costed as one slanted segment
    instead, its transit (often the headwind leg home at cruise speed, the highest power of the
    flight) was blended into the slow descent and its power peak lost.
    """

    position_enu_m: tuple[float, float, float]
    dwell_s: float = 0.0
    lands: bool = False


@dataclass(frozen=True, slots=True, kw_only=True)
class LegBudget:
    """The GCS's pre-departure expectation for one leg (LEG_BUDGETS)."""

    time_s: float
    energy_wh: float


@dataclass(frozen=True, slots=True, kw_only=True)
class RemainingMission:
    """The rest of the mission from here, and going home directly instead."""

    time_s: float
    next_seq: int
    distance_m: float
    flight_time_s: float
    energy_wh: float
    leg_time_s: tuple[float, ...]  # remaining legs, the current one first
    leg_energy_wh: tuple[float, ...]
    profile: PowerProfile  # the planned load from now on (hover after the last item)
    budget_time_s: float | None  # what the pre-departure budgets allowed for the same legs
    budget_energy_wh: float | None
    home_distance_m: float
    home_time_s: float
    home_energy_wh: float
    hover_power_w: float
    cruising: bool  # on a straight, away from its ends: ground speed should be the cruise speed
    track_en: tuple[float, float]  # unit vector of the current leg (0, 0) when not cruising


class AuxiliaryEstimator:
    """``update(sample, now_s, ...)``; keeps when the vehicle arrived at the item it dwells at."""

    def __init__(self, *, items: tuple[MissionItemPlan, ...], launch_enu_m: tuple[float, float, float],
                 params: PerformanceParams, budgets: tuple[LegBudget, ...] | None = None,
                 resume_seq: int = 0,
                 resume_from_enu_m: tuple[float, float, float] | None = None) -> None:
        """``launch_enu_m`` is home; leg ``resume_seq`` starts at ``resume_from_enu_m`` when given
        (a replanned mission is flown from the hover point, not from home)."""
        if not items:
            raise ValueError("the auxiliary model needs at least one mission item")
        if budgets is not None and len(budgets) != len(items):
            raise ValueError(f"{len(budgets)} leg budgets for {len(items)} items")
        self._items = items
        self._positions = np.array([i.position_enu_m for i in items], dtype=np.float64)
        self._dwell = np.array([i.dwell_s for i in items], dtype=np.float64)
        self._lands = np.array([i.lands for i in items], dtype=bool)
        self._launch = np.asarray(launch_enu_m, dtype=np.float64)
        self._starts = np.vstack([self._launch[None, :], self._positions[:-1]])
        if resume_from_enu_m is not None and 0 <= resume_seq < len(items):
            self._starts[resume_seq] = np.asarray(resume_from_enu_m, dtype=np.float64)
        self._params = params
        self._budgets = budgets
        self._arrived_at: dict[int, float] = {}

    def update(self, sample: TelemetrySample, now_s: float, *, condition: FlightCondition,
               power_scale: float = 1.0) -> RemainingMission:
        seq = min(max(sample.mission_seq, 0), len(self._items) - 1)
        pos = np.asarray(sample.position_enu_m, dtype=np.float64)
        target = self._positions[seq]
        if np.linalg.norm(target - pos) <= ARRIVED_M:
            self._arrived_at.setdefault(seq, now_s)
        dwell_left = self._dwell[seq] - (now_s - self._arrived_at[seq]
                                         if seq in self._arrived_at else 0.0)
        starts = np.vstack([pos[None, :], self._positions[seq:-1]])
        ends = self._positions[seq:]
        model = FlightCondition(wind_east_m_s=condition.wind_east_m_s,
                                wind_north_m_s=condition.wind_north_m_s,
                                speed_factor=condition.speed_factor)
        # A landing leg: the transit at the start's altitude, then the descent (zero elsewhere).
        lands = self._lands[seq:]
        turn = np.where(lands[:, None], np.column_stack([ends[:, :2], starts[:, 2]]), ends)
        dist_a, time_a, energy_a = segment_resources(starts, turn, self._params, model)
        dist_b, time_b, energy_b = segment_resources(turn, ends, self._params, model)
        dist = dist_a + dist_b
        hover_w = hover_power_w(self._params, model) * power_scale + condition.extra_power_w
        dwell = np.concatenate([[max(dwell_left, 0.0)], self._dwell[seq + 1:]])

        def watts(energy: Array, time_s: Array) -> Array:
            return np.where(time_s > 0, energy * 3600.0 / np.where(time_s > 0, time_s, 1.0),
                            hover_w) * power_scale + condition.extra_power_w

        transit_w, descent_w = watts(energy_a, time_a), watts(energy_b, time_b)
        leg_time = time_a + time_b + dwell
        leg_energy = (transit_w * time_a + descent_w * time_b + hover_w * dwell) / 3600.0
        durations = np.column_stack([time_a, time_b, dwell]).ravel()
        powers = np.column_stack([transit_w, descent_w, np.full_like(dwell, hover_w)]).ravel()
        home_d, home_t, home_e = segment_resources(pos, self._launch, self._params, model)
        cruising, track = self.cruise_state(sample, now_s)
        budget_t, budget_e = self._budget(seq, float(leg_time[0]), now_s)
        return RemainingMission(
            time_s=now_s, next_seq=seq, distance_m=float(dist.sum()),
            flight_time_s=float(leg_time.sum()), energy_wh=float(leg_energy.sum()),
            leg_time_s=tuple(float(v) for v in leg_time),
            leg_energy_wh=tuple(float(v) for v in leg_energy),
            profile=PowerProfile(durations_s=tuple(float(v) for v in durations),
                                 power_w=tuple(float(v) for v in powers), tail_power_w=hover_w),
            budget_time_s=budget_t, budget_energy_wh=budget_e,
            home_distance_m=float(home_d), home_time_s=float(home_t),
            home_energy_wh=float(home_e) * power_scale
            + condition.extra_power_w * float(home_t) / 3600.0,
            hover_power_w=hover_w, cruising=cruising, track_en=track,
        )

    def cruise_state(self, sample: TelemetrySample, now_s: float) -> tuple[bool, tuple[float, float]]:
        """Whether the vehicle is cruising its current leg (away from both ends), and the track."""
        seq = min(max(sample.mission_seq, 0), len(self._items) - 1)
        pos = np.asarray(sample.position_enu_m, dtype=np.float64)
        if np.linalg.norm(self._positions[seq] - pos) <= ARRIVED_M:
            self._arrived_at.setdefault(seq, now_s)
        start, end = self._starts[seq], self._positions[seq]
        leg = end[:2] - start[:2]
        length = float(np.hypot(*leg))
        if seq in self._arrived_at or length < 2 * CRUISE_GATE_M or abs(end[2] - pos[2]) > 2.0:
            return False, (0.0, 0.0)
        track = leg / length
        along = float(np.dot(pos[:2] - start[:2], track))
        rel = pos[:2] - start[:2]
        off = float(abs(track[0] * rel[1] - track[1] * rel[0]))
        inside = CRUISE_GATE_M <= along <= length - CRUISE_GATE_M and off < 5.0
        return inside, (float(track[0]), float(track[1])) if inside else (0.0, 0.0)

    def _budget(self, seq: int, current_leg_s: float, now_s: float) -> tuple[float | None, float | None]:
        if self._budgets is None:
            return None, None
        current = self._budgets[seq]
        later = self._budgets[seq + 1:]
        # The current leg's budget counts in proportion to what is left of it.
        share = min(current_leg_s / current.time_s, 1.0) if current.time_s > 0 else 0.0
        return (current.time_s * share + sum(b.time_s for b in later),
                current.energy_wh * share + sum(b.energy_wh for b in later))
