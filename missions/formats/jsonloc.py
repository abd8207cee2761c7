"""JSON with line numbers for errors, without slowing down the files that are fine.

Files are parsed with the C decoder. Only when a reader finds a problem is the text parsed again
with the pure-Python scanner, which records where each object and array starts, so the error can
name the line of the offending key.
"""

from __future__ import annotations

import json
import json.decoder
import json.scanner
from collections.abc import Sequence

from missions.bounded import json_loads
from missions.errors import MissionFormatError

Path = Sequence[str | int]


class BadConstant:
    """Stands in for JSON's non-standard NaN/Infinity literals, which no mission file may use."""

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text


def decode_text(data: bytes | str, *, file: str) -> str:
    if isinstance(data, str):
        return data
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise MissionFormatError(
            file=file, line=line, field="encoding", problem="not UTF-8 text",
            value=data[exc.start : exc.start + 4],
        ) from None


def loads(text: str, *, file: str) -> object:
    """The JSON value, within missions.bounded's nesting and integer bounds."""
    try:
        return json_loads(text, file=file, parse_constant=BadConstant)
    except json.JSONDecodeError as exc:
        raise MissionFormatError(
            file=file, line=exc.lineno, field="json", problem=exc.msg,
            value=text[exc.pos : exc.pos + 12] or None,
        ) from None


def field_name(path: Path) -> str:
    out = ""
    for step in path:
        out += f"[{step}]" if isinstance(step, int) else (f".{step}" if out else step)
    return out or "(document)"


class Locator:
    """Maps a JSON path to a line; built on first use by a second, position-recording parse."""

    def __init__(self, text: str) -> None:
        self.text = text
        self._spans: dict[int, tuple[int, int]] | None = None
        self._root: object = None
        self._start = 0

    def _build(self) -> dict[int, tuple[int, int]]:
        spans: dict[int, tuple[int, int]] = {}

        def parse_object(s_and_end: tuple[str, int], *args: object) -> tuple[object, int]:
            result, end = json.decoder.JSONObject(s_and_end, *args)  # type: ignore[arg-type]
            spans[id(result)] = (s_and_end[1] - 1, end)
            return result, end

        def parse_array(s_and_end: tuple[str, int], *args: object) -> tuple[object, int]:
            result, end = json.decoder.JSONArray(s_and_end, *args)  # type: ignore[arg-type]
            spans[id(result)] = (s_and_end[1] - 1, end)
            return result, end

        decoder = json.JSONDecoder(parse_constant=BadConstant)
        decoder.parse_object = parse_object  # type: ignore[assignment]
        decoder.parse_array = parse_array  # type: ignore[assignment]
        scan = json.scanner.py_make_scanner(decoder)
        self._start = len(self.text) - len(self.text.lstrip())
        try:
            self._root, _ = scan(self.text, self._start)
        except (StopIteration, ValueError, RecursionError):
            self._root = None
        return spans

    def line(self, path: Path) -> int:
        """The 1-based line of ``path``: its key, else its innermost enclosing container."""
        if self._spans is None:
            self._spans = self._build()
        spans, text, node, pos = self._spans, self.text, self._root, self._start
        for step in path:
            span = spans.get(id(node))
            if span is None:
                break
            pos = span[0]
            if isinstance(node, dict) and isinstance(step, str) and step in node:
                key_at = text.find(json.dumps(step), span[0], span[1])
                pos = key_at if key_at >= 0 else pos
                node = node[step]
            elif isinstance(node, list) and isinstance(step, int) and 0 <= step < len(node):
                node = node[step]
                child = spans.get(id(node))
                if child is None:
                    break
                pos = child[0]
            else:
                break
        return text.count("\n", 0, pos) + 1


class JsonSource:
    """A parsed JSON file that can turn a path into a located MissionFormatError."""

    def __init__(self, data: bytes | str, *, file: str) -> None:
        self.file = file
        self.text = decode_text(data, file=file)
        self.root = loads(self.text, file=file)
        self.locator = Locator(self.text)

    def error(self, path: Path, problem: str, value: object = None) -> MissionFormatError:
        return MissionFormatError(
            file=self.file, line=self.locator.line(path), field=field_name(path),
            problem=problem, value=value,
        )

    def obj(self, value: object, path: Path) -> dict[str, object]:
        if not isinstance(value, dict):
            raise self.error(path, "must be an object", value)
        return value

    def arr(self, value: object, path: Path, length: int | None = None) -> list[object]:
        if not isinstance(value, list):
            raise self.error(path, "must be an array", value)
        if length is not None and len(value) != length:
            raise self.error(path, f"must have exactly {length} values", len(value))
        return value

    def num(self, value: object, path: Path, *, null_is_nan: bool = False) -> float:
        if value is None and null_is_nan:
            return float("nan")
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(path, "must be a number", value)
        out = float(value)
        if out in (float("inf"), float("-inf")):
            raise self.error(path, "must be finite", value)
        return out

    def int_(self, value: object, path: Path, lo: int, hi: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise self.error(path, f"must be an integer in {lo}..{hi}", value)
        return value

    def bool_(self, value: object, path: Path) -> bool:
        if not isinstance(value, bool):
            raise self.error(path, "must be true or false", value)
        return value

    def str_(self, value: object, path: Path) -> str:
        if not isinstance(value, str):
            raise self.error(path, "must be a string", value)
        return value

    def plain(self, value: object, path: Path) -> object:
        """Check a verbatim subtree holds only what a standard JSON writer can write back."""
        if isinstance(value, BadConstant):
            raise self.error(path, "NaN/Infinity are not JSON (use null)", value)
        if isinstance(value, dict):
            for key, sub in value.items():
                self.plain(sub, [*path, key])
        elif isinstance(value, list):
            for i, sub in enumerate(value):
                self.plain(sub, [*path, i])
        elif isinstance(value, float) and value in (float("inf"), float("-inf")):
            raise self.error(path, "must be finite", value)
        return value
