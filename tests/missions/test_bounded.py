"""missions.bounded: what every parser and loader may be made to read."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import pytest

from missions.bounded import (
    MAX_DEPTH, MAX_FILE_BYTES, MAX_INT_DIGITS, BoundedLoader, PureBoundedLoader, json_loads,
    read_bounded, yaml_load,
)
from missions.errors import InputBoundError
from missions.loader import DATA_DIR

LOADERS = [BoundedLoader, PureBoundedLoader]


def _nested(n: int) -> str:
    return "[" * n + "]" * n


def test_a_file_at_the_bound_is_read(tmp_path: Path) -> None:
    path = tmp_path / "full.bin"
    with path.open("wb") as fh:
        fh.truncate(MAX_FILE_BYTES)
    assert len(read_bounded(path)) == MAX_FILE_BYTES


def test_a_file_past_the_bound_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "big.plan"
    with path.open("wb") as fh:
        fh.truncate(MAX_FILE_BYTES + 1)
    with pytest.raises(InputBoundError, match=r"big\.plan: <file>: is larger than the 16 MiB"):
        read_bounded(path)


def test_a_character_device_is_refused() -> None:
    with pytest.raises(InputBoundError, match="not a regular file.*character device"):
        read_bounded("/dev/zero")


def test_a_directory_is_refused(tmp_path: Path) -> None:
    with pytest.raises(InputBoundError, match="not a regular file.*directory"):
        read_bounded(tmp_path)


def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    errors: list[BaseException] = []

    def read() -> None:
        try:
            read_bounded(fifo)
        except BaseException as exc:  # noqa: BLE001 - handed to the test thread
            errors.append(exc)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(5.0)
    assert not reader.is_alive()
    assert isinstance(errors[0], InputBoundError) and "FIFO" in str(errors[0])


def test_a_missing_file_is_an_os_error(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        read_bounded(tmp_path / "none.plan")


def test_json_integer_at_the_digit_bound_is_read() -> None:
    assert json_loads("[" + "9" * MAX_INT_DIGITS + "]", file="f") == [int("9" * MAX_INT_DIGITS)]


def test_json_integer_past_the_digit_bound_names_its_line() -> None:
    text = '{\n "a":\n ' + "1" * 401 + "}"
    with pytest.raises(InputBoundError, match=r"f\.json:3: number: an integer may have at most 30"):
        json_loads(text, file="f.json")


def test_json_integer_past_pythons_str_limit_is_refused_before_conversion() -> None:
    with pytest.raises(InputBoundError, match="5001 characters"):
        json_loads("[" + "1" * 5001 + "]", file="f")


def test_json_nested_to_the_bound_is_read() -> None:
    assert json_loads(_nested(MAX_DEPTH), file="f") is not None


def test_json_nested_past_the_bound_is_refused() -> None:
    with pytest.raises(InputBoundError, match="nested deeper than 64"):
        json_loads(_nested(MAX_DEPTH + 1), file="f")


def test_json_nested_ten_thousand_deep_is_refused_without_recursion_error() -> None:
    with pytest.raises(InputBoundError, match="f:1: .*nested deeper than 64"):
        json_loads(_nested(10_000), file="f")


@pytest.mark.parametrize("loader", LOADERS)
def test_yaml_integer_at_the_digit_bound_is_read(loader: type[BoundedLoader]) -> None:
    assert yaml_load("a: " + "9" * MAX_INT_DIGITS, file="f", loader=loader) == {
        "a": int("9" * MAX_INT_DIGITS)}


@pytest.mark.parametrize("loader", LOADERS)
def test_yaml_integer_past_the_digit_bound_names_line_and_field(loader: type[BoundedLoader]
                                                                ) -> None:
    text = "a:\n  b: " + "1" * 401 + "\n"
    with pytest.raises(InputBoundError, match=r"f\.yaml:2: a\.b: an integer may have at most 30"):
        yaml_load(text, file="f.yaml", loader=loader)


@pytest.mark.parametrize("loader", LOADERS)
def test_yaml_sexagesimal_integer_counts_every_digit(loader: type[BoundedLoader]) -> None:
    with pytest.raises(InputBoundError, match="at most 30 digits"):
        yaml_load("a: 1" + ":59" * 20, file="f", loader=loader)


@pytest.mark.parametrize("loader", LOADERS)
def test_yaml_nested_to_the_bound_is_read(loader: type[BoundedLoader]) -> None:
    assert yaml_load("a: " + _nested(MAX_DEPTH - 1), file="f", loader=loader) is not None


@pytest.mark.parametrize("loader", LOADERS)
def test_yaml_nested_past_the_bound_is_refused(loader: type[BoundedLoader]) -> None:
    with pytest.raises(InputBoundError, match="nested deeper than 64"):
        yaml_load("a: " + _nested(MAX_DEPTH), file="f", loader=loader)


@pytest.mark.parametrize("loader", LOADERS)
def test_yaml_nested_ten_thousand_deep_is_refused(loader: type[BoundedLoader]) -> None:
    with pytest.raises(InputBoundError, match="nested deeper than 64"):
        yaml_load("a: " + _nested(10_000), file="f", loader=loader)


@pytest.mark.parametrize("loader", LOADERS)
def test_yaml_recursive_alias_is_refused(loader: type[BoundedLoader]) -> None:
    with pytest.raises(InputBoundError, match="nested deeper than 64"):
        yaml_load("a: &x [*x]", file="f", loader=loader)


@pytest.mark.parametrize("loader", LOADERS)
def test_yaml_shared_aliases_are_checked_once(loader: type[BoundedLoader]) -> None:
    """A 'billion laughs' document: 9 levels of 9 aliases each stay one node per level."""
    lines = ["l0: &l0 [x]"] + [f"l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * 9)}]"
                               for k in range(1, 10)]
    assert len(yaml_load("\n".join(lines), file="f", loader=loader)["l9"]) == 9


@pytest.mark.parametrize("loader", LOADERS)
def test_yaml_reads_exponent_floats_as_yaml_1_2_does(loader: type[BoundedLoader]) -> None:
    assert yaml_load("a: 1e-5", file="f", loader=loader) == {"a": 1e-5}


def _depth_and_digits(value: object, depth: int = 1) -> tuple[int, int]:
    if isinstance(value, dict | list):
        children = value.values() if isinstance(value, dict) else value
        found = [_depth_and_digits(v, depth + 1) for v in children]
        return max([depth, *(d for d, _ in found)]), max([0, *(n for _, n in found)])
    digits = len(str(abs(value))) if isinstance(value, int) and not isinstance(value, bool) else 0
    return depth - 1, digits


@pytest.mark.parametrize("path", sorted(DATA_DIR.rglob("*.yaml")), ids=lambda p: p.name)
def test_shipped_data_is_well_inside_the_bounds(path: Path) -> None:
    data = read_bounded(path)
    depth, digits = _depth_and_digits(yaml_load(data, file=str(path)))
    assert len(data) < MAX_FILE_BYTES // 100
    assert depth <= MAX_DEPTH // 8
    assert digits <= MAX_INT_DIGITS // 3
