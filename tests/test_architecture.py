"""The import rules between the packages, checked on the source tree (AST, no imports run)."""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("missions", "gcs", "onboard", "mavlink_sim", "campaigns")


def _modules() -> list[Path]:
    return sorted(p for pkg in PACKAGES if (ROOT / pkg).is_dir() for p in (ROOT / pkg).rglob("*.py"))


@functools.cache
def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


@functools.cache
def _imports(path: Path) -> frozenset[str]:
    tree = _tree(path)
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return frozenset(names)


def _top(name: str) -> str:
    return name.split(".")[0]


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _may_use_pymavlink(rel: str) -> bool:
    name = rel.rsplit("/", 1)[-1]
    return (rel.startswith("missions/mavlink/") or "link" in name or "/link/" in rel
            or rel.startswith("mavlink_sim/server") or rel.startswith("mavlink_sim/endpoint"))


def _may_use_rich(rel: str) -> bool:
    name = rel.rsplit("/", 1)[-1]
    return name in ("cli.py", "console.py", "__main__.py") or "/bench/" in f"/{rel}"


PURE_PREFIXES = ("gcs/replan/", "onboard/estimators/", "onboard/faults", "onboard/policy",
                 "mavlink_sim/vehicle", "mavlink_sim/battery/", "mavlink_sim/physics")


def _is_pure(rel: str) -> bool:
    if rel.startswith("missions/"):
        return not (rel.startswith("missions/mavlink/") or rel.endswith(("cli.py", "console.py")))
    return rel.startswith(PURE_PREFIXES)


MODULES = _modules()


def test_there_are_modules_to_check() -> None:
    """The scan sees the packages (a vacuous pass would hide a broken glob)."""
    assert len(MODULES) > 20


@pytest.mark.parametrize("path", MODULES, ids=_rel)
def test_pymavlink_only_at_the_link_edges(path: Path) -> None:
    """Only missions/mavlink/ and link modules import pymavlink."""
    rel = _rel(path)
    if not _may_use_pymavlink(rel):
        assert "pymavlink" not in {_top(n) for n in _imports(path)}, rel


@pytest.mark.parametrize("path", MODULES, ids=_rel)
def test_mavsdk_only_in_tests(path: Path) -> None:
    """MAVSDK is a third-party client for tests, never a product import."""
    assert "mavsdk" not in {_top(n) for n in _imports(path)}, _rel(path)


@pytest.mark.parametrize("path", MODULES, ids=_rel)
def test_rich_only_in_cli_and_console(path: Path) -> None:
    """Only CLI/console (and benchmark printing) modules import rich."""
    rel = _rel(path)
    if not _may_use_rich(rel):
        assert "rich" not in {_top(n) for n in _imports(path)}, rel


@pytest.mark.parametrize("path", [p for p in MODULES if _is_pure(_rel(p))], ids=_rel)
def test_pure_cores_import_no_io_frameworks(path: Path) -> None:
    """Pure modules import no pymavlink, asyncio, rich or socket: data and time come in."""
    banned = {"pymavlink", "asyncio", "rich", "socket", "mavsdk"}
    assert not (banned & {_top(n) for n in _imports(path)}), _rel(path)


@pytest.mark.parametrize("path", MODULES, ids=_rel)
def test_part_boundaries(path: Path) -> None:
    """gcs and onboard never import each other; missions imports no part; the sim only missions."""
    rel = _rel(path)
    tops = {_top(n) for n in _imports(path)}
    part = rel.split("/")[0]
    forbidden = {
        "gcs": {"onboard", "mavlink_sim"},
        "onboard": {"gcs", "mavlink_sim"},
        "mavlink_sim": {"gcs", "onboard"},
        "missions": {"gcs", "onboard", "mavlink_sim", "campaigns"},
        # campaigns is the in-process composition root (sim + agent + planner): it may import
        # every part, and no part imports it.
        "campaigns": set(),
    }[part]
    if part != "campaigns":
        forbidden = forbidden | {"campaigns"}
    assert not (tops & forbidden), f"{rel} imports {tops & forbidden}"


@pytest.mark.parametrize("path", [p for p in MODULES if _rel(p).startswith("onboard/")], ids=_rel)
def test_agent_never_reads_the_autopilots_battery_estimate(path: Path) -> None:
    """The agent estimates remaining life itself: BATTERY_STATUS remaining fields are off limits."""
    tree = _tree(path)
    names = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
    names |= {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)
              and isinstance(n.value, str)}
    assert not ({"battery_remaining", "time_remaining"} & names), _rel(path)
