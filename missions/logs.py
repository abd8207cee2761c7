"""Log lines of every service, the same way: ``text`` (with a timestamp, for a terminal or a
file) or ``journal`` (no timestamp, since journald stamps each line itself, and a syslog
priority prefix ``<N>`` that journald turns into the line's priority).

``auto`` (the default) picks ``journal`` when stderr is the stream systemd connected to the
journal: ``JOURNAL_STREAM`` holds that stream's ``device:inode``, and it must match stderr's (a
child process that inherited the variable but writes elsewhere keeps its timestamps).
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from collections.abc import Mapping
from typing import TextIO

LOG_FORMATS = ("auto", "text", "journal")
TEXT_FORMAT = "%(asctime)s %(levelname)s %(name)s %(message)s"
JOURNAL_FORMAT = "<%(priority)d>%(levelname)s %(name)s %(message)s"
# syslog priorities (RFC 5424) of the logging levels, as sd-daemon(3) prefixes them
_PRIORITY = ((logging.CRITICAL, 2), (logging.ERROR, 3), (logging.WARNING, 4), (logging.INFO, 6))


def stderr_is_journal(environ: Mapping[str, str] | None = None,
                      stream: TextIO | None = None) -> bool:
    """True when ``stream`` (stderr) is the journal stream systemd set ``JOURNAL_STREAM`` for."""
    value = (os.environ if environ is None else environ).get("JOURNAL_STREAM", "")
    device, _, inode = value.partition(":")
    if not (device.isdigit() and inode.isdigit()):
        return False
    try:
        info = os.fstat((stream or sys.stderr).fileno())
    except (OSError, ValueError, AttributeError):
        return False
    return (info.st_dev, info.st_ino) == (int(device), int(inode))


def resolve_format(log_format: str, environ: Mapping[str, str] | None = None,
                   stream: TextIO | None = None) -> str:
    """``text`` or ``journal``; ``auto`` by where stderr goes."""
    if log_format not in LOG_FORMATS:
        raise ValueError(f"log format: one of {', '.join(LOG_FORMATS)} (got {log_format!r})")
    if log_format != "auto":
        return log_format
    return "journal" if stderr_is_journal(environ, stream) else "text"


class JournalFormatter(logging.Formatter):
    """``<priority>LEVEL name message``, without a timestamp."""

    def __init__(self) -> None:
        super().__init__(JOURNAL_FORMAT)

    def format(self, record: logging.LogRecord) -> str:
        record.priority = next((p for level, p in _PRIORITY if record.levelno >= level), 7)
        return super().format(record)


def formatter(log_format: str) -> logging.Formatter:
    """The formatter of a resolved format (``text`` or ``journal``)."""
    return JournalFormatter() if resolve_format(log_format) == "journal" \
        else logging.Formatter(TEXT_FORMAT)


def setup_logging(log_format: str = "auto", *, level: int = logging.INFO,
                  handler: logging.Handler | None = None) -> None:
    """The root logger writes to stderr in ``log_format`` (or to ``handler``, as it is)."""
    if handler is None:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(formatter(log_format))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(level)


def add_log_format_flag(parser: argparse.ArgumentParser, *, default: str | None = None) -> None:
    """``--log-format auto|text|journal`` on a service's parser (None: the setting's)."""
    parser.add_argument(
        "--log-format", choices=LOG_FORMATS, default=default,
        help="log lines with a timestamp (text) or without, for journald (journal); auto "
             "(default): journal when stderr is systemd's journal stream (JOURNAL_STREAM)")
