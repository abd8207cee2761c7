"""The agent's cell model: the one-pass OCV lookup against the table's definition."""

from __future__ import annotations

import numpy as np

from onboard.estimators.cell_model import _OCV_GRID_V, _SOC_GRID, ocv_from_table, ocv_v


def test_ocv_lookup_matches_the_table_and_its_end_lines() -> None:
    """Inside the table and along the end slopes past either end, to a picovolt or so."""
    soc = np.linspace(-2.0, 3.0, 20001)
    assert np.abs(ocv_v(soc) - ocv_from_table(soc, _SOC_GRID, _OCV_GRID_V)).max() < 1e-9
