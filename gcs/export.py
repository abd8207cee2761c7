"""`gcs plan --export-problem`: the solver-level instance as JSON, for other tools to solve."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from gcs.replan.problem import ReplanProblem


def export_problem(problem: ReplanProblem, path: Path, *, mods: str, cutoff_m: float) -> Path:
    """Write the problem (after modification A's cutoff when ``mods`` has A), atomically."""
    from gcs.replan.ga import Mods

    with_cutoff = "A" in str(Mods.parse(mods))
    exported = problem.within_cutoff(cutoff_m) if with_cutoff else problem
    doc = exported.to_json()
    doc["cutoff_m"] = cutoff_m if with_cutoff else None
    doc["units"] = {"distance_m": "m", "time_s": "s", "energy_wh": "Wh"}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w") as fh:
        json.dump(doc, fh)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path
