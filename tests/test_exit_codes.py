"""One table of exit codes: missions.exit_codes.ExitCode, which every CLI returns, and the
README's table of exit codes list the same codes in the same order."""

from __future__ import annotations

import re
from pathlib import Path

from missions.exit_codes import ExitCode, killed_by

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("missions", "gcs", "onboard", "mavlink_sim", "campaigns")


def _readme_codes() -> list[tuple[int, str]]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Exit codes", 1)[1].split("\n## ", 1)[0]
    rows = re.findall(r"^\| *([0-9]+) *\| *`([A-Z_]+)` *\|", section, re.MULTILINE)
    return [(int(code), name) for code, name in rows]


def test_the_readme_table_lists_every_exit_code_in_order() -> None:
    assert _readme_codes() == [(int(code), code.name) for code in ExitCode]


def test_the_codes_keep_their_numbers() -> None:
    """What scripts and systemd units (RestartPreventExitStatus=2) rely on."""
    assert {c.name: int(c) for c in ExitCode} == {
        "OK": 0, "INVALID": 1, "BAD_INPUT": 2, "NO_PLAN": 3, "LINK": 4, "INTERRUPTED": 130}
    assert killed_by(2) == ExitCode.INTERRUPTED


def test_no_cli_keeps_its_own_exit_code_constants() -> None:
    """The numbers live in missions/exit_codes.py alone."""
    own = re.compile(r"^\s*EXIT_[A-Z_]+\s*[,=]", re.MULTILINE)
    hits = [str(p.relative_to(ROOT)) for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")
            if own.search(p.read_text(encoding="utf-8"))]
    assert not hits
