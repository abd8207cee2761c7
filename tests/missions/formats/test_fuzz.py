"""Mutated files make the readers raise MissionFormatError with a location, never anything else."""

from __future__ import annotations

import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from missions.errors import MissionFormatError
from missions.formats import Format, dumps, loads, prepare
from tests.missions.formats.helpers import DATA

FUZZ = settings(max_examples=int(__import__("os").environ.get("FUZZ_EXAMPLES", "80")), deadline=None, suppress_health_check=[HealthCheck.too_slow])
SAMPLES = {
    Format.PLAN: (DATA / "sample.plan").read_bytes(),
    Format.YAML: (DATA / "sample.yaml").read_bytes(),
    Format.GEOJSON: dumps(loads((DATA / "sample.plan").read_bytes(), Format.PLAN, file="s"), Format.GEOJSON).encode(),
    Format.WAYPOINTS: dumps(
        prepare(loads((DATA / "sample.plan").read_bytes(), Format.PLAN, file="s"), Format.WAYPOINTS, file="s", lossy=True),
        Format.WAYPOINTS,
    ).encode(),
}


@st.composite
def byte_mutation(draw: st.DrawFn, data: bytes) -> bytes:
    kind = draw(st.sampled_from(["flip", "truncate", "insert", "delete", "swap_lines"]))
    i = draw(st.integers(0, len(data) - 1))
    if kind == "flip":
        return data[:i] + bytes([data[i] ^ (1 << draw(st.integers(0, 7)))]) + data[i + 1 :]
    if kind == "truncate":
        return data[:i]
    if kind == "insert":
        return data[:i] + draw(st.sampled_from([b"\t", b"\n", b",", b"-", b"e", b"{", b"]", b"\xff", b"nan", b"null"])) + data[i:]
    if kind == "delete":
        return data[:i] + data[i + draw(st.integers(1, 8)) :]
    lines = data.split(b"\n")
    a, b = draw(st.integers(0, len(lines) - 1)), draw(st.integers(0, len(lines) - 1))
    lines[a], lines[b] = lines[b], lines[a]
    return b"\n".join(lines)


JSON_REPLACEMENTS = [None, True, "x", -1, 1e308, 2**70, [], {}, [None] * 7, 0.5]


@st.composite
def json_mutation(draw: st.DrawFn, data: bytes) -> bytes:
    """Replace one value anywhere in the JSON tree by one of another type, or drop/swap keys."""
    root = json.loads(data)
    nodes: list[tuple[object, object]] = []

    def walk(node: object) -> None:
        if isinstance(node, dict):
            for k, v in node.items():
                nodes.append((node, k))
                walk(v)
        elif isinstance(node, list):
            for i, v in enumerate(node):
                nodes.append((node, i))
                walk(v)

    walk(root)
    parent, key = draw(st.sampled_from(nodes))
    action = draw(st.sampled_from(["replace", "delete", "swap"]))
    if action == "delete":
        del parent[key]  # type: ignore[attr-defined]
    elif action == "swap":
        other_parent, other_key = draw(st.sampled_from(nodes))
        a, b = parent[key], other_parent[other_key]  # type: ignore[index]
        if a is not other_parent and b is not parent:
            parent[key], other_parent[other_key] = b, a  # type: ignore[index]
    else:
        parent[key] = draw(st.sampled_from(JSON_REPLACEMENTS))  # type: ignore[index]
    return json.dumps(root, indent=2).encode()


def _read_then_write(data: bytes, fmt: Format) -> None:
    """Either a document that every writer accepts after prepare, or our error with a line."""
    try:
        doc = loads(data, fmt, file=f"f.{fmt.value}")
        for target in Format:
            try:
                ready = prepare(doc, target, file="f", lossy=True)
            except MissionFormatError:
                continue
            out = dumps(ready, target)
            loads(out, target, file=f"g.{target.value}")  # what we write we can read
    except MissionFormatError as exc:
        assert exc.file.startswith(("f.", "f", "g.")) and (exc.line is not None or exc.field)
        assert str(exc)


@pytest.mark.parametrize("fmt", list(Format))
@FUZZ
@given(data=st.data())
def test_byte_mutations(fmt: Format, data: st.DataObject) -> None:
    """Byte flips, truncations, insertions, deletions and swapped lines: only our error."""
    _read_then_write(data.draw(byte_mutation(SAMPLES[fmt])), fmt)


@pytest.mark.parametrize("fmt", [Format.PLAN, Format.GEOJSON])
@FUZZ
@given(data=st.data())
def test_json_tree_mutations(fmt: Format, data: st.DataObject) -> None:
    """Type changes, dropped keys and swapped values in the JSON tree: only our error."""
    _read_then_write(data.draw(json_mutation(SAMPLES[fmt])), fmt)


YAML_REPLACEMENTS = ["~", "true", "x", "-1", "[]", "{}", ".inf", "[1, 2]", "{a: 1}", "2001-13-40", "&a x", "*a", "!!binary x"]


@FUZZ
@given(data=st.data())
def test_yaml_value_mutations(data: st.DataObject) -> None:
    """A value on a random line of the YAML replaced by one of another type: only our error."""
    lines = SAMPLES[Format.YAML].decode().splitlines()
    candidates = [i for i, line in enumerate(lines) if ": " in line]
    i = data.draw(st.sampled_from(candidates))
    key = lines[i].split(": ", 1)[0]
    lines[i] = f"{key}: {data.draw(st.sampled_from(YAML_REPLACEMENTS))}"
    _read_then_write("\n".join(lines).encode(), Format.YAML)
