"""Shared fixtures. MAVLINK20 is set once here, before anything imports pymavlink.mavutil."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile

os.environ.setdefault("MAVLINK20", "1")
os.environ.setdefault("MPLBACKEND", "Agg")
# The services' default state directory ($XDG_STATE_HOME/uav-replan/...) is a fresh one per
# test run, so no test writes into the user's ~/.local/state; subprocesses inherit it.
_STATE_HOME = tempfile.mkdtemp(prefix="uav-replan-test-state-")
os.environ["XDG_STATE_HOME"] = _STATE_HOME
atexit.register(shutil.rmtree, _STATE_HOME, ignore_errors=True)
# The classic OP instances are not shipped; beside a checkout the workplace keeps them in
# ../shared/data/op (the tests that need them skip, naming the variable, without).
_OP_DATA = os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data", "op")
if os.path.isdir(_OP_DATA):
    os.environ.setdefault("UAV_REPLAN_OP_DATA", os.path.abspath(_OP_DATA))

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
