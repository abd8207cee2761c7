"""A replan request's limits: what the agent says is left, at the low end of its estimate, minus
what hovering costs until the new mission can start, shrunk by the safety margin. Pure; shared
by the daemon (``gcs.services.situation``, with its measured hover) and the campaigns' in-process
GCS (``campaigns.planner``, with a modelled one)."""

from __future__ import annotations

from missions.mavlink.replan import ReplanRequest
from missions.performance import FlightCondition, PerformanceParams, hover_power_w
from missions.resources import Resources

LOW_TIME_SIGMAS = 1.645  # one-sided 5%: the agent compares flight time at its 5th percentile


def hover_before_start_s(*, planning_s: float, round_trip_s: float,
                         transfer_s: float = 0.0) -> float:
    """How long the vehicle hovers before a new mission can start: the planning deadline, the
    request's round trip and ``transfer_s`` for the upload with its readback."""
    return planning_s + round_trip_s + transfer_s


def planning_margin(*, gcs_margin_frac: float, agent_margin_frac: float) -> float:
    """The GCS plans with at least the margin the agent asks for."""
    return max(gcs_margin_frac, agent_margin_frac)


def condition_of(req: ReplanRequest) -> FlightCondition:
    """The flight condition the request reports: wind, speed factor, parasitic power."""
    return FlightCondition(wind_east_m_s=req.wind_east_m_s, wind_north_m_s=req.wind_north_m_s,
                           speed_factor=req.speed_factor, extra_power_w=req.parasitic_power_w)


def limits_for(req: ReplanRequest, *, params: PerformanceParams, condition: FlightCondition,
               hover_s: float, margin: float) -> Resources:
    """Plan on the low end of the agent's estimate, the same end its triggers compare (energy
    and distance minus one sigma, flight time at the 5th percentile): planning on the mean while
    the agent judges by the low end would hand back a plan the agent itself calls short. Then
    ``hover_s`` of hovering at the condition's hover power comes off, and ``margin`` of what is
    left."""
    hover_wh = hover_power_w(params, condition) * hover_s / 3600.0
    keep = 1.0 - margin
    energy_wh = req.remaining_energy_wh - max(req.remaining_energy_std_wh, 0.0)
    time_s = req.remaining_flight_time_s - LOW_TIME_SIGMAS * max(
        req.remaining_flight_time_std_s, 0.0)
    distance_m = req.remaining_distance_m - max(req.remaining_distance_std_m, 0.0)
    return Resources(
        distance_m=max(distance_m, 0.0) * keep,
        time_s=max(time_s - hover_s, 0.0) * keep,
        energy_wh=max(energy_wh - hover_wh, 0.0) * keep,
    )
