"""MAVProxy for the routing tests: found in this interpreter's environment, run with our dialect.

MAVProxy is optional (``make mavproxy`` installs it with ``pip install --no-deps MAVProxy``).
Its ``--dialect uav_replan`` makes pymavlink import ``pymavlink.dialects.v20.uav_replan``
(docs/dialect.md). The tests do not write into the installed pymavlink: they give MAVProxy a
copy of the package made of links to the installed files, plus the dialect module generated
into its ``dialects/v20`` (``missions.mavlink.regenerate``), first on its PYTHONPATH.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

MAVPROXY = Path(sys.executable).with_name("mavproxy.py")


def mavproxy_or_skip() -> Path:
    if importlib.util.find_spec("MAVProxy") is None or not MAVPROXY.is_file():
        pytest.skip("MAVProxy is not installed in this environment (make mavproxy: "
                    "pip install --no-deps MAVProxy)")
    return MAVPROXY


def dialect_overlay(directory: Path) -> Path:
    """A PYTHONPATH entry whose pymavlink is the installed one plus ``uav_replan``."""
    import pymavlink

    from missions.mavlink.regenerate import generate

    real = Path(pymavlink.__file__).resolve().parent
    top = directory / "pymavlink"
    if (top / "dialects" / "v20" / "uav_replan.py").is_file():
        return directory
    for source, target, keep in ((real, top, "dialects"),
                                 (real / "dialects", top / "dialects", "v20"),
                                 (real / "dialects" / "v20", top / "dialects" / "v20", "")):
        target.mkdir(parents=True, exist_ok=True)
        for entry in source.iterdir():
            if entry.name not in (keep, "__pycache__"):
                (target / entry.name).symlink_to(entry)
    generate(top / "dialects" / "v20" / "uav_replan.py")
    return directory


def argv(*, masters: list[str], outs: list[str], dialect: bool,
         overlay: Path | None = None) -> list[str]:
    """MAVProxy headless: no console, no state on disk, only its link module (which does the
    forwarding). With ``dialect`` it loads uav_replan from ``overlay``."""
    command = [str(mavproxy_or_skip()), *(f"--master={m}" for m in masters),
               *(f"--out={o}" for o in outs), "--mavversion=2.0", "--daemon",
               "--non-interactive", "--no-state", "--default-modules=link"]
    if dialect:
        if overlay is None:
            raise ValueError("the dialect needs the overlay")
        return ["env", f"PYTHONPATH={overlay}", *command, "--dialect=uav_replan"]
    return command


def start(command: list[str], log: Path) -> subprocess.Popen[bytes]:
    with log.open("wb") as out:
        return subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True,
                                env={**os.environ, "MAVLINK20": "1"})
