from __future__ import annotations

from mavlink_sim.impair.cli import main

raise SystemExit(main())
