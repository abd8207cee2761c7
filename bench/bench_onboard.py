"""Onboard benchmark, the script form of ``onboard bench`` (the driver is campaigns.onboard_bench).

    .venv/bin/python bench/bench_onboard.py                       # summary JSON on stdout
    .venv/bin/python bench/bench_onboard.py --json out/bench_onboard.json --seeds 6
    .venv/bin/python bench/bench_onboard.py fit-cell              # re-derive the agent's cell model

The names tests and notebooks used from here (``fly``, ``FlightSpec``, ...) are re-exported.
"""

from __future__ import annotations

import sys

from campaigns.onboard_bench import (  # noqa: F401 (re-exported)
    EOD_AFTER_S, PERIOD_S, CellFit, FlightRecord, FlightSpec, InjectedFault, Mission, Noise,
    Vehicle, characterise_cell, default_mission, fit_cell, fly, main, outcome, run_bench,
)

if __name__ == "__main__":
    sys.exit(main())
