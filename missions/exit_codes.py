"""The exit codes of every uav-replan command (``gcs``, ``onboard``, ``mavlink-sim``,
``missions``), in one place; README.md's table of exit codes lists the same (a test checks it).

Light on purpose (``enum`` only): every CLI imports it before any implementation module.
"""

from __future__ import annotations

from enum import IntEnum


class ExitCode(IntEnum):
    """What a command's exit status means."""

    OK = 0  # done; a service stopped by SIGTERM, SIGINT or SIGHUP also exits 0
    INVALID = 1  # `missions validate`/`show` found problems; `gcs demo` failed to fly
    BAD_INPUT = 2  # bad arguments, configuration or input file, or a port another process holds
    NO_PLAN = 3  # no feasible plan
    LINK = 4  # no vehicle answered, an upload did not verify, or arming/starting was refused
    INTERRUPTED = 130  # Ctrl-C (128 + SIGINT)


def killed_by(signum: int) -> int:
    """The shell's convention for a run that a signal ended: 128 + the signal's number."""
    return 128 + int(signum)
