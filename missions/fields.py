"""Typed field access for loaded YAML/JSON documents, with errors that name file and field path."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

from missions.errors import ScenarioError

T = TypeVar("T")
_MISSING = object()


class Fields:
    """A mapping being read, remembering its file and path (``vehicle.battery.series_cells``)."""

    def __init__(self, data: object, *, file: str, path: str = "") -> None:
        if not isinstance(data, dict):
            raise ScenarioError(file=file, field=path or "<top>", problem="must be a mapping",
                                value=data)
        self.data: dict[str, Any] = data
        self.file = file
        self.path = path
        self._read: set[str] = set()

    def where(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def error(self, key: str, problem: str, value: object = None) -> ScenarioError:
        return ScenarioError(file=self.file, field=self.where(key), problem=problem, value=value)

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default: object = _MISSING) -> Any:
        self._read.add(key)
        if key not in self.data:
            if default is _MISSING:
                raise self.error(key, "is required")
            return default
        return self.data[key]

    def sub(self, key: str, default: object = _MISSING) -> Fields:
        value = self.raw(key, default)
        return Fields(value, file=self.file, path=self.where(key))

    def number(self, key: str, default: object = _MISSING, *, min_value: float, max_value: float,
               exclusive_min: bool = False) -> float:
        """A finite number within the field's physical range (both ends are required)."""
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.error(key, "must be a finite number", value)
        too_low = value <= min_value if exclusive_min else value < min_value
        if too_low or value > max_value:
            raise self.error(key, _range_text(min_value, max_value, exclusive_min), value)
        return float(value)

    def integer(self, key: str, default: object = _MISSING, *, min_value: int, max_value: int
                ) -> int:
        """An integer within the field's range (both ends are required)."""
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, "must be an integer", value)
        if not min_value <= value <= max_value:
            raise self.error(key, _range_text(min_value, max_value, False), value)
        return value

    def string(self, key: str, default: object = _MISSING, *, choices: tuple[str, ...] | None = None
               ) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str) or not value:
            raise self.error(key, "must be a non-empty string", value)
        if choices is not None and value not in choices:
            raise self.error(key, f"must be one of {', '.join(choices)}", value)
        return value

    def items(self, key: str, default: object = _MISSING) -> list[Any]:
        value = self.raw(key, default)
        if not isinstance(value, list):
            raise self.error(key, "must be a list", value)
        return value

    def each(self, key: str, read: Callable[[Fields], T], default: object = _MISSING) -> list[T]:
        return [read(Fields(v, file=self.file, path=f"{self.where(key)}[{i}]"))
                for i, v in enumerate(self.items(key, default))]

    def reject_unknown(self) -> None:
        """Refuse keys nobody read: a typo must not silently fall back to a default."""
        unknown = sorted(set(self.data) - self._read, key=str)
        if unknown:
            raise self.error(str(unknown[0]), "is not a known field", self.data[unknown[0]])


def _range_text(lo: float, hi: float, exclusive_min: bool) -> str:
    if exclusive_min:
        return f"must be > {lo:g} and <= {hi:g}"
    return f"must be within {lo:g}..{hi:g}"
