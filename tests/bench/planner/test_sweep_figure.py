"""The sweep drawn as heatmaps, and the sweep files it is drawn from."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bench.planner.sweep_figure import draw_sweep, plot_sweep, read_sweeps, sweep_grid
from missions.plotting import plt

CELLS = [{"population": p, "generations": g, "mean_reward": float(p + g), "mean_time_s": 0.1}
         for p in (100, 250) for g in (25, 50, 75) if (p, g) != (250, 75)]


def test_the_grid_has_a_row_per_population_and_a_column_per_generation_count() -> None:
    pops, gens, grid = sweep_grid(CELLS, "mean_reward")
    assert pops == [100, 250] and gens == [25, 50, 75]
    assert grid[1, 0] == 275.0 and np.isnan(grid[1, 2])


def test_each_cell_is_written_on_both_heatmaps() -> None:
    fig = draw_sweep([{"scenario": "default", "optimum": 48, "cells": CELLS}])
    reward_ax, time_ax = fig.axes[:2]
    written = sorted(t.get_text() for t in reward_ax.texts)
    n_time = len(time_ax.texts)
    plt.close(fig)
    assert written == sorted(f"{c['mean_reward']:.2f}" for c in CELLS) and n_time == len(CELLS)


def test_the_figure_is_written_where_asked(tmp_path: Path) -> None:
    path = plot_sweep([{"scenario": "default", "cells": CELLS}], tmp_path / "s.png")
    assert path == tmp_path / "s.png" and path.read_bytes()[:4] == b"\x89PNG"


def test_a_file_without_sweeps_is_refused_naming_it(tmp_path: Path) -> None:
    bad = tmp_path / "other.json"
    bad.write_text(json.dumps({"runs": []}))
    with pytest.raises(ValueError, match="other.json: no 'sweeps' list"):
        read_sweeps(bad)


def test_a_cell_without_its_numbers_is_refused_naming_it(tmp_path: Path) -> None:
    bad = tmp_path / "s.json"
    bad.write_text(json.dumps({"sweeps": [{"cells": [{"population": 1}]}]}))
    with pytest.raises(ValueError, match=r"sweeps\[0\].cells"):
        read_sweeps(bad)
