"""The simulator's default UDP ports (a light module: the command line's defaults)."""

from __future__ import annotations

GCS_PORT = 14550  # the ground-station link (the port QGroundControl and `gcs serve` use)
COMPANION_PORT = 14540  # the companion-computer link (the onboard agent's)
