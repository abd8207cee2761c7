"""STATUSTEXT pieces: at most 50 ASCII bytes each, split between words."""

from __future__ import annotations

import pytest

from missions.mavlink.statustext import (
    STATUSTEXT_BYTES, OperatorText, Severity, operator_texts, split_text,
)


def test_a_short_sentence_is_one_message() -> None:
    """Text that fits comes back whole, whitespace collapsed."""
    assert split_text("GCS:  replan 3\nreceived") == ("GCS: replan 3 received",)


def test_a_long_sentence_splits_between_words() -> None:
    """Every piece fits, no word is cut, and the words come back in order."""
    text = " ".join(f"word{k}" for k in range(40))
    pieces = split_text(text)
    assert len(pieces) > 1 and all(len(p.encode()) <= STATUSTEXT_BYTES for p in pieces)
    assert " ".join(pieces) == text


def test_a_word_longer_than_a_message_is_cut() -> None:
    """A 120-character token becomes 50 + 50 + 20."""
    assert [len(p) for p in split_text("x" * 120)] == [50, 50, 20]


def test_non_ascii_becomes_question_marks() -> None:
    """STATUSTEXT is ASCII: other characters are replaced, not dropped."""
    assert split_text("wind 5 m/s → north") == ("wind 5 m/s ? north",)


@pytest.mark.parametrize("text", ["", "   "])
def test_nothing_to_say_is_no_message(text: str) -> None:
    """Blank text gives no message at all."""
    assert split_text(text) == ()


def test_each_sentence_starts_its_own_message() -> None:
    """Two short sentences are two messages with the given severity."""
    assert operator_texts(Severity.WARNING, "RTL: no plan", "GCS: busy") == (
        OperatorText(severity=Severity.WARNING, text="RTL: no plan"),
        OperatorText(severity=Severity.WARNING, text="GCS: busy"))
