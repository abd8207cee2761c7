"""Reading untrusted files within bounds: one helper for every parser and loader.

Every file the tools read (mission files, scenarios, environments, agent and GCS configs) goes
through here, so none of them can be made to read /dev/zero, recurse 10,000 levels deep or
convert a 5,000-digit integer:

- ``read_bounded``: regular files only (no devices, FIFOs or directories), at most
  ``MAX_FILE_BYTES``; a FIFO is opened without blocking and refused;
- ``json_loads`` and ``yaml_load``: containers nested at most ``MAX_DEPTH`` levels and integer
  literals of at most ``MAX_INT_DIGITS`` digits, both checked in the parse hooks, before any value
  is converted (JSON's ``parse_int``; YAML's composed nodes, before construction).

The bounds admit every shipped scenario and environment many times over (the largest, the urban
environment, is 7 KB, nested 4 deep, with no integer longer than 3 digits). A violation raises
``InputBoundError`` naming the file, the line and the value.
"""

from __future__ import annotations

import json
import os
import re
import stat
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from missions.errors import InputBoundError

MAX_FILE_BYTES = 16 * 1024 * 1024
MAX_DEPTH = 64
MAX_INT_DIGITS = 30

_CHUNK = 1 << 20
_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket"))


def read_bounded(path: Path | str, *, limit: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes; OSError when it cannot be opened."""
    name = str(path)
    fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kind = next((k for test, k in _KINDS if test(info.st_mode)), "not a regular file")
            raise InputBoundError(file=name, line=None, field="<file>",
                                  problem="is not a regular file; refusing to read it", value=kind)
        chunks: list[bytes] = []
        size = info.st_size if info.st_size > limit else 0  # a file may grow while it is read
        while size <= limit:
            chunk = os.read(fd, min(_CHUNK, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    finally:
        os.close(fd)
    if size > limit:
        raise InputBoundError(file=name, line=None, field="<file>",
                              problem=f"is larger than the {_mib(limit)} a file may be",
                              value=f"{size} bytes" if size > limit + 1
                              else f"more than {limit} bytes")
    return b"".join(chunks)


def _mib(n: int) -> str:
    return f"{n / (1024 * 1024):g} MiB" if n >= 1024 * 1024 else f"{n} bytes"


def _int_digits(text: str) -> int:
    """Digits of a YAML int literal, the 0x/0o/0b prefix not counted (signs, _ and : are not)."""
    prefixed = text.lstrip("+-")[:2].lower() in ("0x", "0o", "0b")
    return sum(ch.isalnum() for ch in text) - (2 if prefixed else 0)


def _too_long(file: str, line: int | None, field: str, text: str) -> InputBoundError:
    shown = text if len(text) <= 40 else f"{text[:20]}...{text[-8:]} ({len(text)} characters)"
    return InputBoundError(file=file, line=line, field=field,
                           problem=f"an integer may have at most {MAX_INT_DIGITS} digits",
                           value=shown)


def _too_deep(file: str, line: int | None, field: str) -> InputBoundError:
    field = field or "(document)"
    if len(field) > 60:
        field = f"{field[:40]}...({len(field)} characters)"
    return InputBoundError(file=file, line=line, field=field,
                           problem=f"nested deeper than {MAX_DEPTH} levels")


# -- JSON ---------------------------------------------------------------------------------------

_JSON_TOKEN = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"|[\[\]{}]')


def _line_at(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


def _json_deep_line(text: str) -> int | None:
    """The line where nesting first passes MAX_DEPTH (only run once a file is refused)."""
    depth = 0
    for m in _JSON_TOKEN.finditer(text):
        tok = m.group()
        if tok in "[{":
            depth += 1
            if depth > MAX_DEPTH:
                return _line_at(text, m.start())
        elif tok in "]}":
            depth -= 1
    return None


def _json_path(path: list[str | int]) -> str:
    out = ""
    for step in path:
        out += f"[{step}]" if isinstance(step, int) else (f".{step}" if out else step)
    return out


def json_depth_path(root: object) -> list[str | int] | None:
    """The path of the first container nested deeper than MAX_DEPTH, or None (iterative)."""
    stack: list[tuple[object, int, list[str | int]]] = [(root, 1, [])]
    while stack:
        node, depth, path = stack.pop()
        if depth > MAX_DEPTH:
            return path
        if isinstance(node, dict):
            keyed: list[tuple[str | int, object]] = list(node.items())
        else:
            keyed = list(enumerate(node))  # type: ignore[arg-type]
        for key, child in keyed:
            if isinstance(child, dict | list):
                stack.append((child, depth + 1, [*path, key]))
    return None


def json_loads(text: str, *, file: str, **hooks: Callable[[str], Any]) -> object:
    """``json.loads`` within the bounds; json.JSONDecodeError for malformed JSON."""

    def parse_int(digits: str) -> int:
        if len(digits) - digits.startswith("-") > MAX_INT_DIGITS:
            at = text.find(digits)
            raise _too_long(file, _line_at(text, at) if at >= 0 else None, "number", digits)
        return int(digits)

    try:
        root = json.loads(text, parse_int=parse_int, **hooks)
    except RecursionError:
        raise _too_deep(file, _json_deep_line(text), "(document)") from None
    if isinstance(root, dict | list):
        path = json_depth_path(root)
        if path is not None:
            raise _too_deep(file, _json_deep_line(text), _json_path(path))
    return root


# -- YAML ---------------------------------------------------------------------------------------

_INT_TAG = "tag:yaml.org,2002:int"
_Base: type = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def check_yaml_nodes(root: yaml.Node, *, file: str) -> None:
    """Refuse a composed document nested deeper than MAX_DEPTH (an alias cycle is infinitely
    deep) or holding an integer literal longer than MAX_INT_DIGITS; iterative, linear in nodes."""
    seen: dict[int, int] = {}
    stack: list[tuple[yaml.Node, int, str]] = [(root, 1, "")]
    while stack:
        node, depth, where = stack.pop()
        if seen.get(id(node), 0) >= depth:
            continue
        seen[id(node)] = depth
        line = node.start_mark.line + 1 if node.start_mark is not None else None
        if isinstance(node, yaml.ScalarNode):
            if node.tag == _INT_TAG and _int_digits(node.value) > MAX_INT_DIGITS:
                raise _too_long(file, line, where or "(document)", node.value)
            continue
        if depth > MAX_DEPTH:
            raise _too_deep(file, line, where)
        if isinstance(node, yaml.SequenceNode):
            for i, child in enumerate(node.value):
                stack.append((child, depth + 1, f"{where}[{i}]"))
        elif isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                name = key.value if isinstance(key, yaml.ScalarNode) else "?"
                stack.append((key, depth + 1, f"{where}.{name}" if where else str(name)))
                stack.append((value, depth + 1, f"{where}.{name}" if where else str(name)))


class _Bounds:
    """Checks the bounds on the composed document, before anything is constructed."""

    bounded_file = "<yaml>"
    _depth = 0

    def get_single_data(self) -> Any:
        node = self.get_single_node()  # type: ignore[attr-defined]
        if node is None:
            return None
        check_yaml_nodes(node, file=self.bounded_file)
        return self.construct_document(node)  # type: ignore[attr-defined]

    def compose_node(self, parent: Any, index: Any) -> Any:
        """The pure-Python composer recurses per level: stop it before Python's own limit."""
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark  # type: ignore[attr-defined]
                raise _too_deep(self.bounded_file, mark.line + 1 if mark else None, "(document)")
            return super().compose_node(parent, index)  # type: ignore[misc]
        finally:
            self._depth -= 1


class BoundedLoader(_Bounds, _Base):  # type: ignore[misc, valid-type]
    """A safe loader (libyaml's when installed) that checks the bounds before constructing.

    Plain scalars like ``1e-5`` read as floats, as YAML 1.2 reads them (YAML 1.1 makes them
    strings, and people write them).
    """


class PureBoundedLoader(_Bounds, yaml.SafeLoader):  # type: ignore[misc]
    """The same bounds on PyYAML's pure-Python loader (the fallback without libyaml)."""


for _loader in (BoundedLoader, PureBoundedLoader):
    _loader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)[eE][-+]?[0-9]+$"), list("-+0123456789."),
    )


def yaml_problem(exc: yaml.YAMLError) -> tuple[int | None, str]:
    """Where (line from 1, or None) and what, on one line, a YAML parse error says: the one
    wording every loader reports it in (``invalid YAML: ...``)."""
    if isinstance(exc, yaml.MarkedYAMLError):
        mark = exc.problem_mark or exc.context_mark
        what = exc.problem or exc.context or "malformed"
        return (mark.line + 1 if mark is not None else None), f"invalid YAML: {what}"
    first = str(exc).strip().splitlines()[0] if str(exc).strip() else "malformed"
    return None, f"invalid YAML: {first[:120]}"


def yaml_load(text: str | bytes, *, file: str, loader: type[_Bounds] = BoundedLoader) -> Any:
    """One YAML document within the bounds; yaml.YAMLError for malformed YAML."""
    return yaml_load_with_lines(text, file=file, loader=loader)[0]


KeyLines = dict[tuple[str, ...], int]


def yaml_load_with_lines(text: str | bytes, *, file: str,
                         loader: type[_Bounds] = BoundedLoader) -> tuple[Any, KeyLines]:
    """``yaml_load``, and the line (from 1) of every mapping key, by its path of keys (the
    settings loader names ``FILE:LINE`` in its errors)."""
    instance = loader(text)
    instance.bounded_file = file
    try:
        node = instance.get_single_node()  # type: ignore[attr-defined]
        if node is None:
            return None, {}
        check_yaml_nodes(node, file=file)
        return instance.construct_document(node), _key_lines(node)  # type: ignore[attr-defined]
    except yaml.MarkedYAMLError as exc:
        if "nesting depth" not in str(exc.problem):
            raise
        mark = exc.problem_mark
        raise _too_deep(file, mark.line + 1 if mark is not None else None, "(document)") from None
    finally:
        instance.dispose()  # type: ignore[attr-defined]


def _key_lines(root: yaml.Node) -> KeyLines:
    """Mapping keys that are scalars, nested in mappings from the root; iterative."""
    lines: KeyLines = {}
    stack: list[tuple[yaml.Node, tuple[str, ...]]] = [(root, ())]
    seen: set[int] = set()
    while stack:
        node, path = stack.pop()
        if not isinstance(node, yaml.MappingNode) or id(node) in seen:
            continue
        seen.add(id(node))
        for key, value in node.value:
            if isinstance(key, yaml.ScalarNode):
                where = (*path, str(key.value))
                lines.setdefault(where, key.start_mark.line + 1)
                stack.append((value, where))
    return lines
