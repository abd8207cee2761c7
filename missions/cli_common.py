"""What every uav-replan command line shares: ``--version``, ``--json [FILE]`` and the error line.

Light on purpose (argparse, json, sys, pathlib): the parsers are built from it before any
implementation module is imported, so ``--help`` and ``--version`` answer at once. The package
version is looked up only when ``--version`` is given (importlib.metadata scans sys.path).

Conventions (the same for ``gcs``, ``onboard``, ``mavlink-sim`` and ``missions``):

- stdout carries the command's data: its report, or with ``--json`` one JSON object;
- ``--json FILE`` writes that object to FILE and leaves the report on stdout;
- progress, "wrote FILE" notices, logs and errors go to stderr, errors as ``prog: error: ...``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from missions.exit_codes import ExitCode

DISTRIBUTION = "uav-replan"
PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"
STDOUT = "-"  # the const of --json: no FILE given


def package_version() -> str:
    """The installed distribution's version, else the source tree's pyproject.toml's."""
    from importlib import metadata

    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return pyproject_version(PYPROJECT)


def pyproject_version(path: Path) -> str:
    """``[project] version`` of a pyproject.toml; "unknown" if it cannot be read."""
    import tomllib

    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError):
        return "unknown"
    return str(data.get("project", {}).get("version", "unknown"))


class _VersionAction(argparse.Action):
    """argparse's ``version`` action, but the version is read only when the flag is given."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS,
                 default: Any = argparse.SUPPRESS, help: str | None = None) -> None:
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:
        print(f"{parser.prog} {package_version()}")
        parser.exit()


class CliParser(argparse.ArgumentParser):
    """An ArgumentParser with ``--version``. ``add_subparsers`` makes its subparsers of the same
    class, so every subcommand answers ``--version`` too."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if "--version" not in self._option_string_actions:  # a parent parser may bring it
            self.add_argument("--version", action=_VersionAction,
                              help=f"print the program's name and {DISTRIBUTION} version, then exit")


def add_signing_flags(parser: argparse.ArgumentParser) -> None:
    """``--signing-key-file`` and ``--allow-insecure-key``, the same on every service."""
    parser.add_argument("--signing-key-file", default=None, metavar="FILE",
                        help="MAVLink 2 signing key (raw, hex or passphrase; default: "
                             "UAV_REPLAN_SIGNING_KEY / UAV_REPLAN_SIGNING_KEY_FILE; none: "
                             "unsigned, with a warning)")
    parser.add_argument("--allow-insecure-key", action="store_true",
                        help="accept a signing key file that group or others may read or "
                             "change (a warning instead of exit 2)")


class ArgumentError(Exception):
    """Bad arguments: exit 2 with ``prog: error: message`` (``prog``: the (sub)command's). Any
    command's handler may raise it; the program's ``main`` prints it."""

    def __init__(self, message: str, *, prog: str | None = None, usage: str | None = None) -> None:
        super().__init__(message)
        self.message, self.prog, self.usage = message, prog, usage


def add_json_option(parser: argparse.ArgumentParser, what: str) -> None:
    """``--json``: ``what`` as one JSON object on stdout; ``--json FILE``: written to FILE."""
    parser.add_argument("--json", nargs="?", const=STDOUT, default=None, metavar="FILE",
                        help=f"{what} as one JSON object: alone on stdout (instead of the "
                             f"report), or with FILE written there")


def json_on_stdout(args: argparse.Namespace) -> bool:
    """True when ``--json`` was given without FILE: stdout is the JSON object's alone."""
    return getattr(args, "json", None) == STDOUT


def write_json(doc: object, dest: str | Path) -> None:
    """One JSON object: a single line on stdout for ``-``, an indented file otherwise."""
    if str(dest) == STDOUT:
        print(json.dumps(doc), flush=True)
        return
    path = Path(dest)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")


def error_line(prog: str, message: str) -> str:
    """The one spelling of a failure, argparse's: ``prog: error: message``."""
    return f"{prog}: error: {message}"


def fail(prog: str, message: str, code: int = ExitCode.BAD_INPUT) -> int:
    """Print the error line on stderr; return ``code`` for main() to exit with."""
    print(error_line(prog, message), file=sys.stderr)
    return code


def walk_parsers(parser: argparse.ArgumentParser) -> Iterator[argparse.ArgumentParser]:
    """``parser`` and every subcommand's parser under it, depth first (each once)."""
    yield parser
    seen: set[int] = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                if id(sub) not in seen:  # aliases map several names to one parser
                    seen.add(id(sub))
                    yield from walk_parsers(sub)
