from __future__ import annotations

import sys

from mavlink_sim.cli import main

raise SystemExit(main(sys.argv[1:]))
