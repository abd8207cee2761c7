"""Shared fixtures. MAVLINK20 is set once here, before anything imports pymavlink.mavutil."""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402

from missions.environment import Environment  # noqa: E402
from missions.loader import DATA_DIR, load_environment, load_scenario  # noqa: E402
from missions.scenario import Scenario  # noqa: E402


@pytest.fixture(scope="session")
def urban_env() -> Environment:
    return load_environment(DATA_DIR / "environments" / "urban.yaml")


@pytest.fixture(scope="session")
def default_scenario() -> Scenario:
    return load_scenario("default")
