"""The sweep's figure: mean reward and mean time as heatmaps over population x generations.

One row per sweep (unpinned, one pinned core), two heatmaps per row. Every cell is written out,
so a reward range as narrow as 47.7-48.0 still reads; each colour bar has its own axis beside
its heatmap and cannot overlap a label.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from missions.plotting import save  # first: it selects the headless backend

import matplotlib.pyplot as plt  # noqa: E402  isort: skip

_CELL_FIELDS = ("population", "generations", "mean_reward", "mean_time_s")


def sweep_grid(cells: Sequence[dict[str, float]], key: str
               ) -> tuple[list[int], list[int], NDArray[np.float64]]:
    """(populations, generations, values[pop, gen]) from a sweep's cells; NaN where a cell is
    missing."""
    pops = sorted({int(c["population"]) for c in cells})
    gens = sorted({int(c["generations"]) for c in cells})
    grid = np.full((len(pops), len(gens)), np.nan)
    for c in cells:
        grid[pops.index(int(c["population"])), gens.index(int(c["generations"]))] = c[key]
    return pops, gens, grid


def _heatmap(ax: plt.Axes, pops: list[int], gens: list[int], grid: NDArray[np.float64], *,
             title: str, label: str, fmt: str, cmap: str) -> None:
    image = ax.imshow(grid, origin="lower", aspect="auto", cmap=cmap,
                      vmin=np.nanmin(grid), vmax=np.nanmax(grid))
    ax.set_xticks(range(len(gens)), [str(g) for g in gens])
    ax.set_yticks(range(len(pops)), [str(p) for p in pops])
    ax.set_xlabel("generations")
    ax.set_ylabel("population")
    ax.set_title(title, fontsize=9)
    middle = (np.nanmin(grid) + np.nanmax(grid)) / 2.0
    for (i, j), value in np.ndenumerate(grid):
        if np.isfinite(value):
            ax.text(j, i, format(value, fmt), ha="center", va="center", fontsize=6,
                    color="white" if value < middle else "black")
    ax.figure.colorbar(image, ax=ax, label=label, fraction=0.046, pad=0.03)


def plot_sweep(results: Sequence[dict[str, object]], path: Path) -> Path:
    return save(draw_sweep(results), path)


def draw_sweep(results: Sequence[dict[str, object]]) -> plt.Figure:
    fig, axes = plt.subplots(len(results), 2, figsize=(12, 4.2 * len(results)), squeeze=False,
                             layout="constrained")
    for row, res in zip(axes, results, strict=True):
        where = "one pinned core" if res.get("pinned_core") is not None else "unpinned"
        cells = res["cells"]  # type: ignore[assignment]
        pops, gens, reward = sweep_grid(cells, "mean_reward")  # type: ignore[arg-type]
        _, _, time_s = sweep_grid(cells, "mean_time_s")  # type: ignore[arg-type]
        optimum = res.get("optimum")
        best = f", optimum {optimum:g}" if isinstance(optimum, (int, float)) else ""
        _heatmap(row[0], pops, gens, reward, title=f"{res['scenario']}: mean reward "
                 f"({where}{best})", label="mean reward", fmt=".2f", cmap="viridis")
        _heatmap(row[1], pops, gens, time_s, title=f"{res['scenario']}: mean time ({where})",
                 label="mean time (s)", fmt=".2f", cmap="magma")
    return fig


def read_sweeps(path: Path) -> list[dict[str, object]]:
    """The sweeps of a JSON file ``gcs bench sweep`` wrote; ValueError naming the file and what
    is wrong."""
    from missions.bounded import json_loads, read_bounded
    from missions.errors import MissionFormatError

    try:
        doc = json_loads(read_bounded(path).decode("utf-8"), file=str(path))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, MissionFormatError) as exc:
        raise ValueError(f"{path}: cannot read a sweep: {exc}") from None
    sweeps = doc.get("sweeps") if isinstance(doc, dict) else None
    if not isinstance(sweeps, list) or not sweeps:
        raise ValueError(f"{path}: no 'sweeps' list (a file `gcs bench sweep` wrote has one)")
    for k, res in enumerate(sweeps):
        cells = res.get("cells") if isinstance(res, dict) else None
        if not isinstance(cells, list) or not cells or not all(
                isinstance(c, dict) and all(isinstance(c.get(f), (int, float)) for f in _CELL_FIELDS)
                for c in cells):
            raise ValueError(f"{path}: sweeps[{k}].cells: each cell needs numbers "
                             f"{', '.join(_CELL_FIELDS)}")
    return sweeps
