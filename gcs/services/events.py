"""Structured log lines (``event=NAME key=value ...``) and the replan history the console shows."""

from __future__ import annotations

import logging
import math
from collections import deque
from dataclasses import dataclass


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.3f}".rstrip("0").rstrip(".")
    text = str(value)
    return f'"{text}"' if (" " in text or not text) else text


def log_event(logger: logging.Logger, event: str, *, level: int = logging.INFO,
              **fields: object) -> None:
    """One line a machine can split on spaces and '=' (values with spaces are quoted)."""
    parts = [f"event={event}", *(f"{k}={_fmt(v)}" for k, v in fields.items())]
    logger.log(level, " ".join(parts))


@dataclass(frozen=True, slots=True, kw_only=True)
class ReplanEntry:
    """One request's latest state, for the live view."""

    system_id: int
    request_id: int
    state: str
    reason: str
    reward: float
    item_count: int
    latency_s: float | None  # request received -> final status sent (wall)
    detail: str = ""


class ReplanHistory:
    def __init__(self, maxlen: int = 20) -> None:
        self._entries: deque[ReplanEntry] = deque(maxlen=maxlen)
        self.counts: dict[str, int] = {}

    def record(self, entry: ReplanEntry) -> None:
        for i, e in enumerate(self._entries):
            if (e.system_id, e.request_id) == (entry.system_id, entry.request_id):
                del self._entries[i]
                break
        else:
            self.counts[entry.state] = self.counts.get(entry.state, 0) + 1
        self._entries.append(entry)

    def entries(self) -> list[ReplanEntry]:
        return list(self._entries)
