"""Point-mass kinematics, electrical power and obstacle contact for the simulated multirotor.

Pure: positions are local ENU metres, time comes in as ``dt_s``. The vehicle flies straight at
its target and passes through it exactly: the obstacle-free paths bend 5 cm outside inflated
obstacles, so cutting a corner by an acceptance radius (as PX4 does) would enter one. Speed
along the track is limited by an acceleration; the speed through a bend is limited by the turn
angle, and the direction changes at the bend itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from missions.performance import PerformanceParams, power_at_airspeed_w

Vec3 = tuple[float, float, float]
ARRIVAL_M = 0.05  # closer than this horizontally counts as at the target
ALT_ARRIVAL_M = 0.3


@dataclass(frozen=True, slots=True, kw_only=True)
class Kinematics:
    position_enu_m: Vec3
    velocity_enu_m_s: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class Limits:
    """Speed limits of one move: along the track, up, down, and the track acceleration."""

    speed_m_s: float
    climb_m_s: float
    descent_m_s: float
    accel_m_s2: float = 2.5


def horizontal_distance_m(a: Vec3, b: Vec3) -> float:
    return math.hypot(b[0] - a[0], b[1] - a[1])


def turn_speed_m_s(cruise_m_s: float, a: Vec3, via: Vec3, b: Vec3) -> float:
    """The speed to pass a bend at ``via`` going from a to b: full when straight, 0 for a U-turn."""
    ux, uy = via[0] - a[0], via[1] - a[1]
    vx, vy = b[0] - via[0], b[1] - via[1]
    nu, nv = math.hypot(ux, uy), math.hypot(vx, vy)
    if nu < 1e-6 or nv < 1e-6:
        return 0.0
    cos_turn = (ux * vx + uy * vy) / (nu * nv)
    return cruise_m_s * max(cos_turn, 0.0)


def move_toward(
    state: Kinematics, target: Vec3, limits: Limits, *, exit_speed_m_s: float, dt_s: float,
) -> tuple[Kinematics, bool]:
    """Advance ``dt_s`` toward ``target``; True once there (horizontally and in altitude).

    The track speed ramps with the acceleration limit and brakes so as to cross the target at
    no more than ``exit_speed_m_s``; vertical speed goes straight to its limit (it is small).
    """
    x, y, z = state.position_enu_m
    dx, dy, dz = target[0] - x, target[1] - y, target[2] - z
    dist = math.hypot(dx, dy)
    vx, vy, _ = state.velocity_enu_m_s
    speed = math.hypot(vx, vy)
    if dist <= ARRIVAL_M:
        nx, ny, speed_new, step = x, y, min(speed, exit_speed_m_s), dist
        nx, ny = target[0], target[1]
        ux = uy = 0.0
        if speed_new > 0 and speed > 0:
            ux, uy = vx / speed, vy / speed
    else:
        ux, uy = dx / dist, dy / dist
        exit_v = min(exit_speed_m_s, limits.speed_m_s)
        braking = math.sqrt(exit_v * exit_v + 2.0 * limits.accel_m_s2 * dist)
        wanted = min(limits.speed_m_s, braking)
        # Speed carried from the previous direction counts only as far as it points our way.
        along = max(vx * ux + vy * uy, 0.0) if speed > 0 else 0.0
        dv = limits.accel_m_s2 * dt_s
        speed_new = min(wanted, along + dv) if wanted >= along else max(wanted, along - dv)
        step = speed_new * dt_s
        if step >= dist:
            nx, ny = target[0], target[1]
        else:
            nx, ny = x + ux * step, y + uy * step
    vz_max = limits.climb_m_s if dz > 0 else limits.descent_m_s
    dz_step = max(-vz_max * dt_s, min(vz_max * dt_s, dz))
    nz = z + dz_step
    vz = dz_step / dt_s
    arrived_h = math.hypot(target[0] - nx, target[1] - ny) <= ARRIVAL_M
    arrived = arrived_h and abs(target[2] - nz) <= ALT_ARRIVAL_M
    return Kinematics(position_enu_m=(nx, ny, nz),
                      velocity_enu_m_s=(ux * speed_new, uy * speed_new, vz)), arrived


def brake(state: Kinematics, limits: Limits, *, dt_s: float, hold_z_m: float | None = None,
          vertical_m_s: float = 0.0) -> Kinematics:
    """Slow the horizontal motion to a stop (hold), optionally moving vertically."""
    x, y, z = state.position_enu_m
    vx, vy, _ = state.velocity_enu_m_s
    speed = math.hypot(vx, vy)
    new_speed = max(speed - limits.accel_m_s2 * dt_s, 0.0)
    scale = new_speed / speed if speed > 0 else 0.0
    nvx, nvy = vx * scale, vy * scale
    mean = 0.5 * (1.0 + scale) if speed > 0 else 0.0
    nx, ny = x + vx * mean * dt_s, y + vy * mean * dt_s
    if hold_z_m is not None:
        dz = hold_z_m - z
        vmax = limits.climb_m_s if dz > 0 else limits.descent_m_s
        vertical_m_s = max(-vmax, min(vmax, dz / dt_s))
    return Kinematics(position_enu_m=(nx, ny, z + vertical_m_s * dt_s),
                      velocity_enu_m_s=(nvx, nvy, vertical_m_s))


def stopping_distance_m(speed_m_s: float, accel_m_s2: float) -> float:
    return speed_m_s * speed_m_s / (2.0 * accel_m_s2)


def flight_power_w(
    velocity_enu_m_s: Vec3, wind_en_m_s: tuple[float, float], params: PerformanceParams,
    *, extra_w: float = 0.0,
) -> float:
    """Electrical power: level flight at the airspeed (ground velocity minus wind), plus climb.

    The shared model's rule: climbing adds m g v_z / eta, descending is charged as level flight.
    """
    ax = velocity_enu_m_s[0] - wind_en_m_s[0]
    ay = velocity_enu_m_s[1] - wind_en_m_s[1]
    airspeed = math.hypot(ax, ay)
    return power_at_airspeed_w(airspeed, velocity_enu_m_s[2], params) + extra_w


@dataclass(frozen=True, slots=True, kw_only=True)
class ConvexObstacle:
    """An inflated building: a convex CCW polygon, its bounding box and its id."""

    id: str
    edges: tuple[tuple[float, float, float, float], ...]  # (x0, y0, x1, y1) CCW
    box: tuple[float, float, float, float]  # east_min, east_max, north_min, north_max

    @classmethod
    def from_polygon(cls, obstacle_id: str, poly: list[list[float]]) -> ConvexObstacle:
        pts = [(float(p[0]), float(p[1])) for p in poly]
        edges = tuple((*pts[k], *pts[(k + 1) % len(pts)]) for k in range(len(pts)))
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        return cls(id=obstacle_id, edges=edges, box=(min(xs), max(xs), min(ys), max(ys)))

    def contains(self, east_m: float, north_m: float) -> bool:
        e0, e1, n0, n1 = self.box
        if not (e0 < east_m < e1 and n0 < north_m < n1):
            return False
        for x0, y0, x1, y1 in self.edges:
            if (x1 - x0) * (north_m - y0) - (y1 - y0) * (east_m - x0) <= 0.0:
                return False
        return True


def obstacle_hit(obstacles: tuple[ConvexObstacle, ...], east_m: float, north_m: float
                 ) -> str | None:
    for ob in obstacles:
        if ob.contains(east_m, north_m):
            return ob.id
    return None
