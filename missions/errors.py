"""The error types of the shared domain: each names where the problem is and the bad value."""

from __future__ import annotations


SHOWN_CHARS = 60


def quoted(value: object) -> str:
    """A bad value as an error message shows it: its repr, or for one longer than
    ``SHOWN_CHARS`` its start and end with its length (a 5,000-digit integer or a whole
    document must not flood the terminal)."""
    try:
        text = repr(value)
    except (ValueError, RecursionError):  # an int past Python's digit limit, or deep nesting
        if isinstance(value, int):
            return f"<an integer of about {int(value.bit_length() * 0.30103) + 1} digits>"
        return f"<a {type(value).__name__} too deeply nested to show>"
    if len(text) <= SHOWN_CHARS:
        return text
    return f"{text[:40]}...{text[-8:]} ({len(text)} characters)"


class MissionsError(ValueError):
    """Base of every input error the domain raises; CLIs map it to exit code 2."""


class ScenarioError(MissionsError):
    """A scenario or environment file is malformed.

    The message reads ``FILE: FIELD: problem (got VALUE)`` so an operator can find it.
    """

    def __init__(self, *, file: str, field: str, problem: str, value: object = None) -> None:
        self.file = file
        self.field = field
        self.problem = problem
        self.value = value
        shown = "" if value is None else f" (got {quoted(value)})"
        super().__init__(f"{file}: {field}: {problem}{shown}")


class MissionFormatError(MissionsError):
    """A mission file is malformed: ``FILE:LINE: FIELD: problem``."""

    def __init__(
        self, *, file: str, line: int | None, field: str, problem: str, value: object = None
    ) -> None:
        self.file = file
        self.line = line
        self.field = field
        self.problem = problem
        self.value = value
        where = f"{file}:{line}" if line is not None else file
        shown = "" if value is None else f" (got {quoted(value)})"
        super().__init__(f"{where}: {field}: {problem}{shown}")


class InputBoundError(MissionFormatError):
    """A file refused before it is interpreted: not a regular file, larger than the reading
    bound, nested too deeply, or holding an integer with too many digits (missions.bounded)."""
