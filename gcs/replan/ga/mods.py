"""The paper's modifications A-E as switches; ``vanilla`` is none of them."""

from __future__ import annotations

from dataclasses import dataclass

_LETTERS = "ABCDE"


@dataclass(frozen=True, slots=True, kw_only=True)
class Mods:
    """A: cutoff to T; B: Algorithm 1 initialisation; C: adaptive rates; D: early stop;
    E: restart."""

    cutoff: bool = False
    fast_start: bool = False
    adaptive: bool = False
    early_stop: bool = False
    restart: bool = False

    @classmethod
    def parse(cls, text: str) -> Mods:
        """``"ABCDE"``, ``"AB"``, ``"vanilla"`` or ``"none"`` (case-insensitive)."""
        cleaned = text.strip().upper()
        if cleaned in ("VANILLA", "NONE", ""):
            return cls()
        bad = sorted(set(cleaned) - set(_LETTERS))
        if bad:
            raise ValueError(
                f"unknown modification(s) {''.join(bad)!r} in {text!r}: use A-E or vanilla")
        if len(set(cleaned)) != len(cleaned):
            raise ValueError(f"repeated modification in {text!r}")
        return cls(
            cutoff="A" in cleaned,
            fast_start="B" in cleaned,
            adaptive="C" in cleaned,
            early_stop="D" in cleaned,
            restart="E" in cleaned,
        )

    def __str__(self) -> str:
        flags = (self.cutoff, self.fast_start, self.adaptive, self.early_stop, self.restart)
        letters = "".join(letter for letter, on in zip(_LETTERS, flags) if on)
        return letters or "vanilla"
