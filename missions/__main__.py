"""``python -m missions``: the same as the ``missions`` console script."""

from __future__ import annotations

import sys

from missions.cli import main

sys.exit(main())
