"""The classic Orienteering Problem instances (Tsiligirides sets 1-3) as ReplanProblems.

File format: line 1 ``Tmax P``; then one ``x y score`` line per point, the
first the start, the second the end. Distances are unrounded Euclidean and there is one budget,
so time and energy repeat the distance matrix and every limit is Tmax. Order is free in these
instances: ``order`` is just the file order, and nothing limits the originals.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gcs.replan.problem import ReplanProblem, Resources

DATA_ENV = "UAV_REPLAN_OP_DATA"


class OpFormatError(ValueError):
    """A malformed instance or BKS file; the message names the file and line."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Bks:
    """A best known solution: its reward and whether it is proven optimal."""

    reward: float
    proven_optimal: bool


def data_dir() -> Path | None:
    """``$UAV_REPLAN_OP_DATA``: the folder of the instance sets (``set_*/*.txt``) and
    ``BKS.json``; None when unset (the instances are not shipped)."""
    env = os.environ.get(DATA_ENV)
    return Path(env) if env else None


def _required_data_dir() -> Path:
    root = data_dir()
    if root is None:
        raise OpFormatError(f"{DATA_ENV} is not set: it names the folder of the classic OP "
                            "instances (set_*/*.txt and BKS.json)")
    return root


def instance_paths(root: Path | None = None) -> list[Path]:
    """Every instance file under ``root`` (default ``$UAV_REPLAN_OP_DATA``), sorted by name (the
    name is the BKS key)."""
    root = _required_data_dir() if root is None else root
    return sorted(root.glob("*/*.txt"), key=lambda p: p.stem)


def _numbers(path: Path, lineno: int, line: str, count: int) -> list[float]:
    parts = line.split()
    if len(parts) != count:
        raise OpFormatError(f"{path}:{lineno}: expected {count} numbers, got {line.strip()!r}")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise OpFormatError(f"{path}:{lineno}: not a number in {line.strip()!r}") from None
    if not all(np.isfinite(values)):
        raise OpFormatError(f"{path}:{lineno}: non-finite value in {line.strip()!r}")
    return values


def read_instance(path: Path) -> ReplanProblem:
    """One instance file as a ReplanProblem (start 0, goal 1, candidates 2..n-1)."""
    lines = [(k, ln) for k, ln in enumerate(path.read_text().splitlines(), 1) if ln.strip()]
    if not lines:
        raise OpFormatError(f"{path}:1: empty file")
    tmax, paths = _numbers(path, lines[0][0], lines[0][1], 2)
    if tmax < 0:
        raise OpFormatError(f"{path}:{lines[0][0]}: negative budget {tmax}")
    if paths != 1:
        raise OpFormatError(f"{path}:{lines[0][0]}: only single-path instances, got P={paths:g}")
    points = np.array([_numbers(path, k, ln, 3) for k, ln in lines[1:]]).reshape(-1, 3)
    if len(points) < 2:
        raise OpFormatError(f"{path}:{lines[-1][0]}: need a start and an end point")
    xy = points[:, :2]
    dist = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=-1)
    n = len(points)
    return ReplanProblem(
        node_ids=tuple(str(i) for i in range(n)),
        positions_enu_m=np.column_stack([xy, np.zeros(n)]),
        rewards=points[:, 2],
        distance_m=dist,
        time_s=dist,
        energy_wh=dist,
        start=0,
        goal=1,
        limits=Resources(distance_m=tmax, time_s=tmax, energy_wh=tmax),
        candidates=np.arange(2, n, dtype=np.int64),
        order=np.arange(n, dtype=np.float64),
    )


def load_bks(path: Path | None = None) -> dict[str, Bks]:
    """``BKS.json``: instance name (file stem) -> best known reward."""
    path = _required_data_dir() / "BKS.json" if path is None else path
    try:
        raw = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise OpFormatError(f"{path}:{e.lineno}: {e.msg}") from None
    if not isinstance(raw, dict):
        raise OpFormatError(f"{path}:1: expected an object of instance names")
    out = {}
    for name, entry in raw.items():
        if not isinstance(entry, dict) or "bks" not in entry:
            raise OpFormatError(f"{path}: entry {name!r} has no 'bks': {entry!r}")
        out[name] = Bks(
            reward=float(entry["bks"]), proven_optimal=bool(entry.get("proven_optimal", False))
        )
    return out
