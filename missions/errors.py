"""The error types of the shared domain: each names where the problem is and the bad value."""

from __future__ import annotations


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
        shown = "" if value is None else f" (got {value!r})"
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
        shown = "" if value is None else f" (got {value!r})"
        super().__init__(f"{where}: {field}: {problem}{shown}")


class InputBoundError(MissionFormatError):
    """A file refused before it is interpreted: not a regular file, larger than the reading
    bound, nested too deeply, or holding an integer with too many digits (missions.bounded)."""
