"""The mission file formats and their extensions (a light module: ``missions --help`` lists
them without importing the readers, numpy or yaml)."""

from __future__ import annotations

from enum import StrEnum


class Format(StrEnum):
    PLAN = "plan"
    WAYPOINTS = "waypoints"
    YAML = "yaml"
    GEOJSON = "geojson"


EXTENSIONS = {
    ".plan": Format.PLAN, ".waypoints": Format.WAYPOINTS, ".txt": Format.WAYPOINTS,
    ".yaml": Format.YAML, ".yml": Format.YAML, ".geojson": Format.GEOJSON,
}
