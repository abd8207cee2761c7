"""The by-hand fault injection of docs/sitl.md's ArduPilot walkthrough, run as the docs give it.

The command is read from the docs (the one ``python -c`` line that sets ``SIM_BATT_VOLTAGE``),
so the test breaks if the docs and the SITL part ways.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.sitl.autopilots import ardupilot

pytestmark = [pytest.mark.sitl, pytest.mark.integration, pytest.mark.timeout(300)]

DOCS = Path(__file__).resolve().parents[2] / "docs" / "sitl.md"
COMMAND = re.compile(r'^\s*python -c "(.*SIM_BATT_VOLTAGE.*)"\s*$', re.MULTILINE)


def _documented_code() -> str:
    found = COMMAND.findall(DOCS.read_text(encoding="utf-8"))
    assert len(found) == 1, f"docs/sitl.md: expected one SIM_BATT_VOLTAGE command, got {found}"
    return str(found[0])


def test_the_documented_command_sets_the_ardupilot_fault_and_prints_its_echo(tmp_path: Path) -> None:
    code = _documented_code()
    with ardupilot(tmp_path / "ardupilot"):
        res = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True,
                             text=True, timeout=60, stdin=subprocess.DEVNULL)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "param_id : SIM_BATT_VOLTAGE" in res.stdout and "param_value : 14.8" in res.stdout, \
        res.stdout
