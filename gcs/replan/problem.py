"""The solver-level replanning problem: a directed resource graph, rewards and limits.

Every solver (the GA, the exact MILP, OR-Tools, PyVRP) reads this one structure; `gcs plan
--export-problem` writes it as JSON. Indices are node indices into ``node_ids``.

Resources of an arc i->j include the dwell at j (except at the goal), so the cost of a route is
the plain sum of its arcs.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from missions.resources import Resources

__all__ = ["ReplanProblem", "Resources"]


def _frozen(a: NDArray, dtype: type) -> NDArray:
    out = np.array(a, dtype=dtype, copy=True)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True, kw_only=True)
class ReplanProblem:
    """A modified Orienteering Problem: a path start -> goal maximising reward within limits.

    - ``candidates``: waypoint indices the search may use (after mod A's cutoff, if applied).
    - ``order``: the ordering rank of every node (arc-length position along the original
      trajectory T); an ordered plan visits its waypoints in increasing rank.
    - ``originals``: the remaining original waypoints, in trajectory order.
    - ``max_originals``: most originals a plan may keep (the paper keeps at most remaining - 1);
      None for no such limit.
    - ``distance_to_trajectory_m``: each node's distance to T (Algorithm 1's value function).
    """

    node_ids: tuple[str, ...]
    positions_enu_m: NDArray[np.float64]
    rewards: NDArray[np.float64]
    distance_m: NDArray[np.float64]
    time_s: NDArray[np.float64]
    energy_wh: NDArray[np.float64]
    start: int
    goal: int
    limits: Resources
    candidates: NDArray[np.int64]
    order: NDArray[np.float64]
    originals: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    max_originals: int | None = None
    distance_to_trajectory_m: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        n = len(self.node_ids)
        object.__setattr__(self, "node_ids", tuple(self.node_ids))
        for name in ("distance_m", "time_s", "energy_wh"):
            m = _frozen(getattr(self, name), np.float64)
            if m.shape != (n, n):
                raise ValueError(f"{name} must be {n}x{n}, got {m.shape}")
            if not np.all(np.isfinite(m)) or np.any(m < 0):
                raise ValueError(f"{name} must be finite and non-negative")
            object.__setattr__(self, name, m)
        pos = _frozen(self.positions_enu_m, np.float64)
        if pos.ndim != 2 or pos.shape[0] != n:
            raise ValueError(f"positions_enu_m must have {n} rows, got {pos.shape}")
        object.__setattr__(self, "positions_enu_m", pos)
        rewards = _frozen(self.rewards, np.float64)
        if rewards.shape != (n,):
            raise ValueError(f"rewards must have {n} entries, got {rewards.shape}")
        object.__setattr__(self, "rewards", rewards)
        order = _frozen(self.order, np.float64)
        if order.shape != (n,):
            raise ValueError(f"order must have {n} entries, got {order.shape}")
        object.__setattr__(self, "order", order)
        if not (0 <= self.start < n and 0 <= self.goal < n):
            raise ValueError(f"start {self.start} / goal {self.goal} outside 0..{n - 1}")
        cands = _frozen(self.candidates, np.int64)
        if np.any((cands < 0) | (cands >= n)) or self.start in cands or self.goal in cands:
            raise ValueError("candidates must be node indices other than start and goal")
        # return_index: a plain unique loads numpy.ma to check for a masked array.
        if len(np.unique(cands, return_index=True)[0]) != len(cands):
            raise ValueError("candidates must not repeat")
        # Candidates are kept sorted by the ordering rule so that a mask over them is a route.
        cands = _frozen(cands[np.argsort(order[cands], kind="stable")], np.int64)
        object.__setattr__(self, "candidates", cands)
        object.__setattr__(self, "originals", _frozen(self.originals, np.int64))
        if self.distance_to_trajectory_m is not None:
            object.__setattr__(
                self, "distance_to_trajectory_m", _frozen(self.distance_to_trajectory_m, np.float64)
            )

    @property
    def n(self) -> int:
        return len(self.node_ids)

    def route_resources(self, route: list[int] | NDArray[np.int64]) -> Resources:
        """Resources of start -> route... -> goal."""
        path = [self.start, *[int(i) for i in route], self.goal]
        a, b = np.array(path[:-1]), np.array(path[1:])
        return Resources(
            distance_m=float(self.distance_m[a, b].sum()),
            time_s=float(self.time_s[a, b].sum()),
            energy_wh=float(self.energy_wh[a, b].sum()),
        )

    def route_reward(self, route: list[int] | NDArray[np.int64]) -> float:
        return float(self.rewards[np.asarray(route, dtype=np.int64)].sum()) if len(route) else 0.0

    def check_route(self, route: list[int] | NDArray[np.int64], *, ordered: bool) -> list[str]:
        """Problems with a route, re-checked from scratch; empty when it is feasible."""
        problems: list[str] = []
        route = [int(i) for i in route]
        if len(set(route)) != len(route):
            problems.append(f"repeated waypoint in {route}")
        bad = [i for i in route if i in (self.start, self.goal) or not 0 <= i < self.n]
        if bad:
            problems.append(f"route contains start/goal or unknown nodes: {bad}")
        allowed = set(int(c) for c in self.candidates)
        outside = [i for i in route if i not in allowed]
        if outside:
            problems.append(f"route uses non-candidate nodes: {outside}")
        if ordered and any(self.order[a] > self.order[b] for a, b in zip(route, route[1:])):
            problems.append("route breaks the trajectory order")
        if self.max_originals is not None:
            kept = len(set(route) & set(int(o) for o in self.originals))
            if kept > self.max_originals:
                problems.append(f"keeps {kept} originals, more than {self.max_originals}")
        if not problems:
            used = self.route_resources(route)
            if not used.within(self.limits):
                problems.append(f"resources {used.to_json()} exceed {self.limits.to_json()}")
        return problems

    def to_json(self) -> dict[str, object]:
        """The `--export-problem` form (README documents each key)."""
        return {
            "node_ids": list(self.node_ids),
            "positions_enu_m": self.positions_enu_m.tolist(),
            "rewards": self.rewards.tolist(),
            "distance_m": self.distance_m.tolist(),
            "time_s": self.time_s.tolist(),
            "energy_wh": self.energy_wh.tolist(),
            "start": self.start,
            "goal": self.goal,
            "limits": self.limits.to_json(),
            "candidates": self.candidates.tolist(),
            # Candidates are stored sorted by the ordering rule: this list is the GA's order.
            "order": self.candidates.tolist(),
            "order_rank": self.order.tolist(),
            "originals": self.originals.tolist(),
            "max_originals": self.max_originals,
            "distance_to_trajectory_m": (
                None if self.distance_to_trajectory_m is None
                else self.distance_to_trajectory_m.tolist()
            ),
        }

    @classmethod
    def from_json(cls, data: dict[str, object]) -> ReplanProblem:
        limits = data["limits"]
        assert isinstance(limits, dict)
        n = len(data["node_ids"])  # type: ignore[arg-type]
        return cls(
            node_ids=tuple(data["node_ids"]),  # type: ignore[arg-type]
            positions_enu_m=np.array(data["positions_enu_m"], dtype=np.float64),
            rewards=np.array(data["rewards"], dtype=np.float64),
            distance_m=np.array(data["distance_m"], dtype=np.float64),
            time_s=np.array(data["time_s"], dtype=np.float64),
            energy_wh=np.array(data["energy_wh"], dtype=np.float64),
            start=int(data["start"]),  # type: ignore[arg-type]
            goal=int(data["goal"]),  # type: ignore[arg-type]
            limits=Resources(**{k: float(v) for k, v in limits.items()}),
            candidates=np.array(data["candidates"], dtype=np.int64),
            order=np.array(data.get("order_rank", np.arange(n)), dtype=np.float64),
            originals=np.array(data.get("originals", []), dtype=np.int64),
            max_originals=data.get("max_originals"),  # type: ignore[arg-type]
            distance_to_trajectory_m=(
                None if data.get("distance_to_trajectory_m") is None
                else np.array(data["distance_to_trajectory_m"], dtype=np.float64)
            ),
        )

    def within_cutoff(self, cutoff_m: float) -> ReplanProblem:
        """Modification A: the same problem with candidates farther than ``cutoff_m`` from T dropped.

        Originals lie on T (distance 0), so they always stay.
        """
        if self.distance_to_trajectory_m is None:
            raise ValueError("the problem has no distance_to_trajectory_m: cannot apply a cutoff")
        keep = self.candidates[self.distance_to_trajectory_m[self.candidates] <= cutoff_m]
        return replace(self, candidates=keep)

    def save(self, path: Path) -> None:
        path.write_text(json.dumps(self.to_json()))
