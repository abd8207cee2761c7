"""missions.logs: log lines without their own timestamp when journald is the sink."""

from __future__ import annotations

import logging
import os
import sys

import pytest

from missions.logs import JournalFormatter, resolve_format, stderr_is_journal


def _record(level: int) -> logging.LogRecord:
    return logging.LogRecord("gcs.x", level, __file__, 1, "event=%s", ("up",), None)


def test_journal_lines_carry_a_priority_and_no_timestamp() -> None:
    fmt = JournalFormatter()
    assert fmt.format(_record(logging.INFO)) == "<6>INFO gcs.x event=up"
    assert fmt.format(_record(logging.WARNING)).startswith("<4>WARNING ")
    assert fmt.format(_record(logging.DEBUG)).startswith("<7>")


def test_auto_is_journal_only_when_stderr_is_the_journal_stream(tmp_path: object) -> None:
    st = os.fstat(sys.stderr.fileno())
    assert stderr_is_journal({"JOURNAL_STREAM": f"{st.st_dev}:{st.st_ino}"})
    assert resolve_format("auto", {"JOURNAL_STREAM": f"{st.st_dev}:{st.st_ino}"}) == "journal"
    assert resolve_format("auto", {"JOURNAL_STREAM": f"{st.st_dev}:{st.st_ino + 1}"}) == "text"
    assert resolve_format("auto", {}) == "text"
    assert resolve_format("journal", {}) == "journal"
    with pytest.raises(ValueError, match="log format"):
        resolve_format("json", {})
