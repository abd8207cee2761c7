"""`gcs campaign` stopped by a signal (Ctrl-C, SIGTERM, a closed terminal's SIGHUP) takes its
pool's workers with it: none is left running."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.services import ROOT, descendants, kill_left, service_env, still_running

pytestmark = [pytest.mark.integration,
              pytest.mark.skipif(not sys.platform.startswith("linux"),
                                 reason="reads process trees from /proc")]


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_stopped_campaign_leaves_no_worker(signum: int, tmp_path: Path) -> None:
    proc = subprocess.Popen([sys.executable, "-m", "gcs", "campaign", "--scenarios", "400",
                             "--policy", "rtl", "--workers", "2", "--out", str(tmp_path)],
                            cwd=ROOT, env=service_env(), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    workers: dict[int, int] = {}
    try:
        deadline = time.monotonic() + 60
        while len(workers) < 2 and time.monotonic() < deadline and proc.poll() is None:
            workers = descendants(proc.pid)
            time.sleep(0.2)
        assert len(workers) >= 2, "the campaign's pool never started"
        time.sleep(1.0)  # the workers are flying draws
        os.kill(proc.pid, signum)
        proc.wait(30)
        assert not still_running(workers)
    finally:
        kill_left(workers)
        if proc.poll() is None:
            proc.kill()
        _, err = proc.communicate(timeout=10)
    assert "Traceback" not in err, err[-2000:]
