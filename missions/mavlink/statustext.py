"""STATUSTEXT for the operator (pure): severities, and text cut to what one message carries.

A ground station lists STATUSTEXT and QGroundControl speaks it; one message carries 50 bytes of
ASCII. ``operator_texts`` turns sentences into messages that each stand alone: a sentence that
does not fit is split between words (a word longer than a message is cut), never mid-frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

STATUSTEXT_BYTES = 50


class Severity(IntEnum):
    """MAV_SEVERITY values the product uses."""

    WARNING = 4
    NOTICE = 5


@dataclass(frozen=True, slots=True, kw_only=True)
class OperatorText:
    severity: Severity
    text: str  # ASCII, at most STATUSTEXT_BYTES


def _ascii(text: str) -> str:
    return " ".join(text.encode("ascii", errors="replace").decode("ascii").split())


def split_text(text: str, limit: int = STATUSTEXT_BYTES) -> tuple[str, ...]:
    """``text`` (made ASCII, whitespace collapsed) in pieces of at most ``limit`` bytes."""
    if limit < 1:
        raise ValueError(f"limit must be >= 1 (got {limit!r})")
    pieces: list[str] = []
    line = ""
    for word in _ascii(text).split(" "):
        while len(word) > limit:
            if line:
                pieces.append(line)
                line = ""
            pieces.append(word[:limit])
            word = word[limit:]
        if not word:
            continue
        if line and len(line) + 1 + len(word) > limit:
            pieces.append(line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    if line:
        pieces.append(line)
    return tuple(pieces)


def operator_texts(severity: Severity, *sentences: str) -> tuple[OperatorText, ...]:
    """One message per sentence that fits, several for one that does not."""
    return tuple(OperatorText(severity=severity, text=piece)
                 for sentence in sentences for piece in split_text(sentence))
