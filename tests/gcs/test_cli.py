"""``gcs``'s composition root: which modules a command loads."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_plan_does_not_load_the_other_subcommands() -> None:
    """``gcs plan`` skips the daemon, bench and campaign modules (seconds of imports)."""
    code = ("import sys; from gcs.cli import build_parser; "
            "build_parser(['plan']).parse_args(['plan', '--solver', 'greedy']); "
            "print(sorted(m for m in ('gcs.daemon_cli', 'gcs.bench.cli', 'campaigns.cli') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=60, check=True)
    assert out.stdout.strip() == "[]"


def test_without_a_command_every_subcommand_is_registered() -> None:
    from gcs.cli import build_parser

    help_text = build_parser([]).format_help()
    assert all(name in help_text for name in ("plan", "serve", "upload", "bench", "campaign"))
