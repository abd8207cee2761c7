"""The import rules between the packages, checked on the source tree (AST, no imports run)."""

from __future__ import annotations

import ast
import functools
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("missions", "gcs", "onboard", "mavlink_sim", "campaigns", "bench")


def _modules() -> list[Path]:
    return sorted(p for pkg in PACKAGES if (ROOT / pkg).is_dir() for p in (ROOT / pkg).rglob("*.py"))


@functools.cache
def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


@dataclass(frozen=True)
class ImportSite:
    """One module a source file imports, and whether it does so at import time (module level)."""

    name: str
    module_level: bool


DYNAMIC_IMPORTERS = frozenset({"__import__", "import_module"})


def _import_sites(tree: ast.Module) -> frozenset[ImportSite]:
    """Every import: statements, and ``__import__``/``importlib.import_module`` calls (a string
    import is an import too). A call whose argument is not a literal counts every dotted string
    in the file that names a module of ours, so a loop over names is seen as well."""
    sites: set[ImportSite] = set()
    ours = _our_module_names(tree)
    for node, module_level in _walk_with_scope(tree):
        if isinstance(node, ast.Import):
            sites.update(ImportSite(a.name, module_level) for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            sites.add(ImportSite(node.module, module_level))
            sites.update(ImportSite(f"{node.module}.{a.name}", module_level) for a in node.names)
        elif isinstance(node, ast.Call) and _called_name(node) in DYNAMIC_IMPORTERS and node.args:
            arg = node.args[0]
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                sites.add(ImportSite(arg.value, module_level))
            else:
                sites.update(ImportSite(name, module_level) for name in ours)
    return frozenset(sites)


def _walk_with_scope(tree: ast.Module) -> list[tuple[ast.AST, bool]]:
    """Every node, with True where it runs at import time (outside any function body)."""
    out: list[tuple[ast.AST, bool]] = []

    def visit(node: ast.AST, module_level: bool) -> None:
        out.append((node, module_level))
        inner = module_level and not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                       ast.Lambda))
        for child in ast.iter_child_nodes(node):
            visit(child, inner)

    visit(tree, True)
    return out


def _called_name(call: ast.Call) -> str | None:
    f = call.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None


def _our_module_names(tree: ast.Module) -> set[str]:
    """Dotted names of our modules among the file's strings ("gcs.demo"; a bare "gcs" is too
    often a plain word, a dict key or a log name, to count)."""
    return {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)
            and isinstance(n.value, str) and "." in n.value and _top(n.value) in PACKAGES
            and all(part.isidentifier() for part in n.value.split("."))}


@functools.cache
def _sites(path: Path) -> frozenset[ImportSite]:
    return _import_sites(_tree(path))


@functools.cache
def _imports(path: Path) -> frozenset[str]:
    return frozenset(site.name for site in _sites(path))


def _top(name: str) -> str:
    return name.split(".")[0]


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _may_use_pymavlink(rel: str) -> bool:
    """The link edges, and the benchmark scripts that measure links as a MAVLink peer would."""
    name = rel.rsplit("/", 1)[-1]
    return (rel.startswith("missions/mavlink/") or "link" in name or "/link/" in rel
            or rel.startswith("mavlink_sim/server") or rel.startswith("mavlink_sim/endpoint/")
            or rel.startswith("bench/bench_"))


def _may_use_rich(rel: str) -> bool:
    name = rel.rsplit("/", 1)[-1]
    return (name in ("cli.py", "console.py", "__main__.py")
            or any(f"/{part}/" in f"/{rel}" for part in ("cli", "bench")))


PURE_PREFIXES = ("gcs/replan/", "onboard/estimators/", "onboard/faults", "onboard/policy",
                 "mavlink_sim/vehicle/", "mavlink_sim/battery/")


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
    """Only missions/mavlink/, link modules and benchmark scripts import pymavlink."""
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


# The composition roots: campaigns (sim + agent + planner in one process) and bench (every
# benchmark). Each may import every part, bench campaigns too, and campaigns never bench. No
# part imports a root, except for one hook in each of three command-line modules, which imports
# one root module inside a function, so that building the parser (and --help) never loads it:
# `gcs campaign` (campaigns.cli), `gcs bench` (bench.planner.commands) and `onboard bench`
# (bench.onboard.flights).
ROOTS = ("campaigns", "bench")
ROOT_HOOKS = {"gcs/cli/__init__.py": "campaigns.cli", "gcs/cli/bench.py": "bench.planner.commands",
              "onboard/cli.py": "bench.onboard.flights"}


def _is_hook(rel: str, site: ImportSite) -> bool:
    hook = ROOT_HOOKS.get(rel)
    return hook is not None and not site.module_level and _names_hook(site.name, hook)


def _names_hook(name: str, hook: str) -> bool:
    """``from bench.onboard import flights`` and ``from campaigns.cli import register`` name
    their hook too (as ``bench.onboard`` and ``campaigns.cli.register``)."""
    return name in (hook, hook.rpartition(".")[0]) or name.startswith(f"{hook}.")


@pytest.mark.parametrize("path", MODULES, ids=_rel)
def test_part_boundaries(path: Path) -> None:
    """gcs and onboard never import each other; missions imports no part; the sim only missions;
    no part imports a composition root but through its hook; campaigns never imports bench."""
    rel = _rel(path)
    tops = {_top(s.name) for s in _sites(path) if not _is_hook(rel, s)}
    part = rel.split("/")[0]
    forbidden = {
        "gcs": {"onboard", "mavlink_sim"},
        "onboard": {"gcs", "mavlink_sim"},
        "mavlink_sim": {"gcs", "onboard"},
        "missions": {"gcs", "onboard", "mavlink_sim"},
        "campaigns": {"bench"},
        "bench": set(),
    }[part]
    if part not in ROOTS:
        forbidden = forbidden | set(ROOTS)
    assert not (tops & forbidden), f"{rel} imports {tops & forbidden}"


@pytest.mark.parametrize("rel", sorted(ROOT_HOOKS))
def test_each_hook_imports_its_module_lazily(rel: str) -> None:
    """The gcs and onboard hooks import their root's module, only it, and only inside a
    function."""
    sites = {s for s in _sites(ROOT / rel) if _top(s.name) in ROOTS}
    assert sites and all(not s.module_level for s in sites), (rel, sites)
    assert all(_names_hook(s.name, ROOT_HOOKS[rel]) for s in sites), sites


def test_a_hook_names_only_its_own_module() -> None:
    """The onboard hook may import bench.onboard.flights, not the rest of bench."""
    hook = ROOT_HOOKS["onboard/cli.py"]
    assert _names_hook("bench.onboard", hook) and _names_hook("bench.onboard.flights.run", hook)
    assert not _names_hook("bench.planner.commands", hook) and not _names_hook("bench", hook)


def test_a_string_import_is_an_import() -> None:
    """importlib.import_module("onboard.agent") is seen, as a plain import would be."""
    tree = ast.parse("import importlib\n"
                     "def f():\n    return importlib.import_module('onboard.agent')\n")
    assert ImportSite("onboard.agent", module_level=False) in _import_sites(tree)


def test_a_dynamic_import_counts_the_module_names_in_the_file() -> None:
    """__import__(name) over a tuple of names: every name of ours in the file is an import."""
    tree = ast.parse("for m in ('gcs.demo', 'campaigns.cli'):\n    __import__(m)\n")
    assert {s.name for s in _import_sites(tree)} >= {"gcs.demo", "campaigns.cli"}


@pytest.mark.parametrize("path", [p for p in MODULES if _rel(p).startswith("onboard/")], ids=_rel)
def test_agent_never_reads_the_autopilots_battery_estimate(path: Path) -> None:
    """The agent estimates remaining life itself: BATTERY_STATUS remaining fields are off limits."""
    tree = _tree(path)
    names = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
    names |= {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)
              and isinstance(n.value, str)}
    assert not ({"battery_remaining", "time_remaining"} & names), _rel(path)


def _private_uses_across_parts(tree: ast.Module, part: str) -> list[str]:
    """``from gcs.x import _y`` and ``gcs.x._y`` / ``mod._y`` (``mod`` imported from another
    part) in a module of ``part``: another part's private names, reached from outside it."""
    found: list[str] = []
    foreign: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0 \
                and _top(node.module) in PACKAGES and _top(node.module) != part:
            for alias in node.names:
                if _is_private(alias.name):
                    found.append(f"from {node.module} import {alias.name}")
                foreign.add(alias.asname or alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if _top(alias.name) in PACKAGES and _top(alias.name) != part:
                    foreign.add(alias.asname or _top(alias.name))
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _is_private(node.attr):
            root = node.value
            while isinstance(root, ast.Attribute):
                root = root.value
            if isinstance(root, ast.Name) and root.id in foreign:
                found.append(f"{root.id}...{node.attr} (line {node.lineno})")
    return found


def _is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


@pytest.mark.parametrize("path", MODULES, ids=_rel)
def test_no_part_reaches_into_another_parts_private_names(path: Path) -> None:
    """Parts meet through public names only: a leading underscore stays inside its part."""
    rel = _rel(path)
    assert not _private_uses_across_parts(_tree(path), rel.split("/")[0]), rel


# Private names of the standard library's argparse that its subcommand plumbing needs.
ARGPARSE_INTERNALS = frozenset({"_SubParsersAction", "_actions"})


def _private_attributes_of_other_objects(tree: ast.Module) -> list[str]:
    """``obj._name`` where ``obj`` is not self, cls or super() and no code in this module
    defines ``_name`` (an object's private state read from outside its own class's module)."""
    own: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            own.add(node.name)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            own.add(node.attr)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            own.add(node.id)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            own.add(node.target.id)
    found = []
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Attribute) and _is_private(node.attr)):
            continue
        value = node.value
        if isinstance(value, ast.Name) and value.id in ("self", "cls"):
            continue
        if isinstance(value, ast.Call) and getattr(value.func, "id", None) == "super":
            continue
        if node.attr in own or node.attr in ARGPARSE_INTERNALS:
            continue
        found.append(f"{ast.unparse(node)} (line {node.lineno})")
    return found


@pytest.mark.parametrize("path", MODULES, ids=_rel)
def test_no_module_reads_another_objects_private_state(path: Path) -> None:
    """An object's underscored attributes are read in the module that defines them only."""
    assert not _private_attributes_of_other_objects(_tree(path)), _rel(path)


def test_private_state_of_another_object_is_seen() -> None:
    tree = ast.parse("def f(agent):\n    return agent._health\n")
    assert _private_attributes_of_other_objects(tree) == ["agent._health (line 2)"]


def test_private_state_defined_in_the_same_module_is_allowed() -> None:
    tree = ast.parse("class K:\n    def __init__(self):\n        self._x = 1\n"
                     "    def same(self, other):\n        return other._x\n")
    assert _private_attributes_of_other_objects(tree) == []


def test_a_private_import_from_another_part_is_seen() -> None:
    tree = ast.parse("from gcs.services.situation import _remaining\n"
                     "import onboard.agent as agent\nagent._state\n")
    assert len(_private_uses_across_parts(tree, "campaigns")) == 2


def test_a_private_name_inside_its_own_part_is_allowed() -> None:
    tree = ast.parse("from gcs.services.situation import _remaining\n")
    assert _private_uses_across_parts(tree, "gcs") == []
