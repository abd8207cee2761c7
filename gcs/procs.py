"""Child processes that never outlive the process that started them.

Every launcher in the project goes through here: ``gcs demo``'s simulator, agent and daemon
and the SITL autopilots of ``gcs demo --sitl`` (``popen_kwargs``), and the process pools of ``gcs serve``, ``gcs bench`` and ``gcs campaign``
(``pool_kwargs``). A parent that stops normally or on SIGINT, SIGTERM or SIGHUP stops its
children itself; this covers the case it cannot handle, SIGKILL (or a crash): on Linux each
child asks the kernel, with ``prctl(PR_SET_PDEATHSIG, SIGTERM)``, for a SIGTERM when its parent
dies, so the services still shut down in order (the simulator writes its outcome, the daemon
stops its own planner workers).

Two limits of PR_SET_PDEATHSIG, and what we do about them:
  * it fires when the *thread* that forked the child ends, not only the process; our launchers
    start children from the main thread (ProcessPoolExecutor spawns its workers in ``submit``,
    which every caller here runs on the main thread or its event loop);
  * a parent that dies before the child's ``prctl`` leaves nobody to signal, so the child checks
    afterwards that its parent is still the one that started it, and ends itself if not.

Elsewhere than Linux it does nothing, and children rely on the parent's own shutdown.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os
import signal
import sys
from collections.abc import Callable
from typing import Any

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


@functools.cache
def _prctl() -> Callable[..., int] | None:
    """libc's prctl, looked up once in the parent: a forked child must not dlopen."""
    if not sys.platform.startswith("linux"):
        return None
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    return libc.prctl  # type: ignore[no-any-return]


def die_with_parent(parent_pid: int) -> None:
    """In a child: SIGTERM for us when our parent dies; ended now if it is already gone."""
    prctl = _prctl()
    if prctl is None:
        return
    prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    if os.getppid() != parent_pid:  # the parent died before the prctl: no signal will come
        os.kill(os.getpid(), signal.SIGTERM)


def popen_kwargs() -> dict[str, Any]:
    """For ``subprocess.Popen``: the child in its own session (its group can be signalled as
    one, a terminal's Ctrl-C reaches only the launcher) and dying with this process."""
    _prctl()  # resolved before the fork
    return {"start_new_session": True,
            "preexec_fn": functools.partial(die_with_parent, os.getpid())}


def pool_worker_init(parent_pid: int) -> None:
    """A pool worker: it dies with its parent and leaves Ctrl-C to it (the terminal sends
    SIGINT to the whole foreground group; the parent shuts the pool down, so a worker that
    took it too would only print a KeyboardInterrupt traceback)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent_pid)


def pool_kwargs() -> dict[str, Any]:
    """For ``ProcessPoolExecutor``: workers that die with this process and ignore Ctrl-C."""
    return {"initializer": pool_worker_init, "initargs": (os.getpid(),)}
