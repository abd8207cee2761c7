"""The autopilot flavours (a light module: command lines list them without importing numpy)."""

from __future__ import annotations

from enum import StrEnum


class Flavour(StrEnum):
    PX4 = "px4"
    ARDUPILOT = "ardupilot"
