"""Service settings: one convention for every uav-replan service, read by one loader.

A service's settings are a frozen dataclass (``GcsConfig`` for ``gcs serve``/``upload``/
``start``, ``AgentConfig`` for ``onboard run``), nested dataclasses being sections. They come
from four layers, each overriding the one before:

1. the defaults: the dataclass's own, or a base the service starts from (the agent's scenario);
2. a YAML file (``--config FILE``): the fields at top level, or all under the service's section
   key (``gcs:``, ``agent:``; other top-level keys are then left to the other services, so one
   file can hold both); a section is a nested mapping (``policy: {max_replans: 3}``);
3. the environment: the service's prefix and the field's name in capitals, a section's field
   after the section's name and a double underscore (``UAV_GCS_WORKERS=4``,
   ``UAV_AGENT_PERIOD_S=5``, ``UAV_AGENT_POLICY__MAX_REPLANS=3``). Each service reads only its
   own prefix (``UAV_GCS_``, ``UAV_AGENT_``, ``UAV_SIM_`` reserved for the simulator), so one
   environment can serve them all; an unknown name under its own prefix is an error. The
   signing-key variables (``UAV_REPLAN_SIGNING_KEY``, ``UAV_REPLAN_SIGNING_KEY_FILE``) belong
   to every service alike and are read by missions.mavlink.signing;
4. command-line flags.

Values are converted by the field's type, the same way for every service: ``bool`` (``true``/
``false``, ``yes``/``no``, ``on``/``off``, ``1``/``0`` in the environment), ``int`` (at most 30
digits), ``float``, ``str``, ``tuple[str, ...]`` (a YAML list, or comma-separated text) and
``X | None`` (YAML ``null``; ``none``, ``null`` or empty text in the environment). A bad value
raises ``ConfigError`` naming where it came from (``FILE:LINE``, the variable or the flag), the
field and the value; the CLIs exit 2 with it.

Path settings: relative in a file, against the file's folder; relative in a flag, against the
working directory; relative in the environment, refused (a service's working directory is
nobody's choice). Default state lives under ``state_home()``: ``$XDG_STATE_HOME/uav-replan``,
else ``~/.local/state/uav-replan``.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import re
import types
import typing
from collections.abc import Callable, Collection, Mapping
from pathlib import Path
from typing import Any, TypeVar

import yaml

from missions.bounded import MAX_INT_DIGITS, read_bounded, yaml_load_with_lines, yaml_problem
from missions.errors import MissionsError, quoted

T = TypeVar("T")

APP_DIR = "uav-replan"
NO_VALUE: Any = type("NoValue", (), {"__repr__": lambda self: "<no value>"})()
ENV_SEPARATOR = "__"
_TRUE = ("true", "yes", "on", "1")
_FALSE = ("false", "no", "off", "0")
_NONE = ("", "none", "null")
_INT = re.compile(r"[+-]?[0-9]+")


class ConfigError(MissionsError):
    """A bad setting: ``SOURCE: FIELD: problem (got VALUE)``, SOURCE being ``FILE:LINE``, an
    environment variable or a flag (absent for a value nobody set, such as a default)."""

    def __init__(self, problem: str, *, field: str = "", value: object = NO_VALUE,
                 source: str = "") -> None:
        self.problem, self.field, self.value, self.source = problem, field, value, source
        shown = "" if value is NO_VALUE else f" (got {quoted(value)})"
        super().__init__(": ".join([*(p for p in (source, field) if p), problem + shown]))

    def located(self, source: str, *, section: str = "") -> ConfigError:
        """The same error, saying where the value came from and naming its section."""
        field = f"{section}.{self.field}" if section and self.field else (self.field or section)
        return ConfigError(self.problem, field=field, value=self.value,
                           source=self.source or source)


def state_home(environ: Mapping[str, str] | None = None) -> Path:
    """Where services keep state: ``$XDG_STATE_HOME/uav-replan`` (an absolute XDG_STATE_HOME
    only, as the XDG base directory specification says), else ``~/.local/state/uav-replan``."""
    env = os.environ if environ is None else environ
    xdg = env.get("XDG_STATE_HOME", "")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".local" / "state"
    return base / APP_DIR


def env_name(prefix: str, dotted: str) -> str:
    """The variable of a (dotted) setting: ``env_name("UAV_AGENT_", "policy.max_replans")`` is
    ``UAV_AGENT_POLICY__MAX_REPLANS``."""
    return prefix + ENV_SEPARATOR.join(dotted.split(".")).upper()


def setting_names(cls: type) -> dict[str, Any]:
    """Every leaf setting of a settings dataclass: dotted name -> its type."""
    return _schema(cls)[0]


def load_settings(cls: type[T], *, prefix: str, section: str, path: Path | None = None,
                  environ: Mapping[str, str] | None = None,
                  flags: Mapping[str, tuple[str, object]] | None = None,
                  base: T | None = None,
                  bounds: Mapping[str, tuple[float, float]] | None = None,
                  env_parsers: Mapping[str, Callable[[str], object]] | None = None,
                  paths: Collection[str] = ()) -> T:
    """The settings ``cls`` from its four layers (the module's docstring).

    ``prefix``: the service's environment prefix (``UAV_GCS_``); ``section``: the key under
    which a shared file holds them (``gcs``); ``flags``: dotted name -> (the flag's spelling,
    its value), None meaning not given; ``base``: the defaults to start from (``cls()``);
    ``bounds``: dotted name -> (low, high), the range a file, variable or flag may set (code may
    go beyond it); ``env_parsers``: dotted name -> how that variable's text becomes a value
    (``connect``: URLs with serial baud rates after commas); ``paths``: the dotted names that
    are filesystem paths (resolved as the module's docstring says).
    """
    leaves, sections = _schema(cls)
    values: dict[str, object] = {}
    origins: dict[str, str] = {}
    if path is not None:
        _read_file(path, section, leaves, sections, paths, values, origins)
    for var in sorted(environ or {}):
        if var.startswith(prefix):
            _read_env(var, (environ or {})[var], prefix, leaves, sections, paths,
                      env_parsers or {}, values, origins)
    for dotted, (flag, value) in (flags or {}).items():
        if value is None:
            continue
        if dotted not in leaves:
            raise KeyError(f"{flag}: {dotted} is no setting of {cls.__name__}")
        if dotted in paths and isinstance(value, str | Path):
            value = os.path.abspath(value)
        values[dotted] = _from_value(value, leaves[dotted], dotted, flag)
        origins[dotted] = flag
    for dotted, (lo, hi) in (bounds or {}).items():
        if dotted in values:
            _check_bounds(values[dotted], lo, hi, dotted, origins[dotted])
    start = base if base is not None else cls()
    return _build(start, values, origins, "")  # type: ignore[no-any-return]


# -- the schema ---------------------------------------------------------------------------------

def _schema(cls: type, prefix: str = "") -> tuple[dict[str, Any], dict[str, type]]:
    hints = typing.get_type_hints(cls)
    leaves: dict[str, Any] = {}
    sections: dict[str, type] = {}
    for f in dataclasses.fields(cls):
        dotted = prefix + f.name
        tp = hints[f.name]
        if isinstance(tp, type) and dataclasses.is_dataclass(tp):
            sections[dotted] = tp
            sub_leaves, sub_sections = _schema(tp, dotted + ".")
            leaves.update(sub_leaves)
            sections.update(sub_sections)
        else:
            leaves[dotted] = tp
    return leaves, sections


def _kind(tp: Any) -> tuple[Any, bool]:
    """(the type without None, whether None is allowed)."""
    if isinstance(tp, types.UnionType) or typing.get_origin(tp) is typing.Union:
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return (args[0] if len(args) == 1 else tp), len(args) < len(typing.get_args(tp))
    return tp, False


def _describe(tp: Any) -> str:
    kind, optional = _kind(tp)
    name = {bool: "true or false", int: "an integer", float: "a number", str: "text"}.get(
        kind, "a list of text" if typing.get_origin(kind) is tuple else str(kind))
    return f"{name} or null" if optional else name


def _known(names: Collection[str], within: str) -> str:
    depth = within.count(".") + 1 if within else 0
    keys = sorted({n.split(".")[depth] for n in names
                   if (not within or n.startswith(within + ".")) and n.count(".") >= depth})
    return ", ".join(keys)


# -- the layers ---------------------------------------------------------------------------------

def _read_file(path: Path, section: str, leaves: Mapping[str, Any],
               sections: Mapping[str, type], paths: Collection[str],
               values: dict[str, object], origins: dict[str, str]) -> None:
    file = str(path)
    try:
        data, lines = yaml_load_with_lines(read_bounded(path).decode("utf-8"), file=file)
    except OSError as exc:
        raise ConfigError(f"cannot read: {exc.strerror or exc}", source=file) from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(f"not UTF-8 text ({exc.reason} at byte {exc.start})",
                          source=file) from exc
    except yaml.YAMLError as exc:
        line, problem = yaml_problem(exc)
        raise ConfigError(problem, source=f"{file}:{line}" if line else file) from None
    except ConfigError:
        raise
    except MissionsError as exc:  # a bound of missions.bounded: it names the file and line
        raise ConfigError(str(exc)) from exc
    keys: tuple[str, ...] = ()
    if isinstance(data, dict) and isinstance(data.get(section), dict):
        data, keys = data[section], (section,)
    if data is None:
        return
    if not isinstance(data, dict):
        raise ConfigError("expected a mapping of settings", source=file)
    folder = Path(os.path.abspath(path)).parent

    def walk(mapping: Mapping[object, object], within: str, at: tuple[str, ...]) -> None:
        for key, value in mapping.items():
            name = str(key)
            dotted = f"{within}.{name}" if within else name
            line = lines.get((*at, name))
            where = f"{file}:{line}" if line is not None else file
            if dotted in sections:
                if not isinstance(value, dict):
                    raise ConfigError("a section: expected a mapping of its settings",
                                      field=dotted, value=value, source=where)
                walk(value, dotted, (*at, name))
            elif dotted in leaves and isinstance(key, str):
                if dotted in paths and isinstance(value, str) and value \
                        and not os.path.isabs(value):
                    value = str(folder / value)
                values[dotted] = _from_value(value, leaves[dotted], dotted, where)
                origins[dotted] = where
            else:
                known = _known(list(leaves) + list(sections), within)
                raise ConfigError(f"unknown setting {name!r} (known: {known})",
                                  field=within, source=where)

    walk(data, "", keys)


def _read_env(var: str, text: str, prefix: str, leaves: Mapping[str, Any],
              sections: Mapping[str, type], paths: Collection[str],
              parsers: Mapping[str, Callable[[str], object]],
              values: dict[str, object], origins: dict[str, str]) -> None:
    dotted = ".".join(var[len(prefix):].lower().split(ENV_SEPARATOR))
    if dotted in sections:
        raise ConfigError(f"{dotted} is a section: set its fields as "
                          f"{var}{ENV_SEPARATOR}FIELD", source=var)
    if dotted not in leaves:
        within = dotted.rsplit(".", 1)[0] if "." in dotted else ""
        if within and within not in sections:
            within = ""
        depth = dotted.count(".")
        known = [env_name(prefix, n) for n in sorted(leaves)
                 if n.startswith(within) and n.count(".") == depth]
        known += [env_name(prefix, n) + f"{ENV_SEPARATOR}*" for n in sorted(sections)
                  if n.startswith(within) and n.count(".") == depth]
        hint = _did_you_mean(dotted, leaves)
        hint = f"did you mean {env_name(prefix, hint)}? " if hint else ""
        raise ConfigError(f"unknown setting ({hint}known: {', '.join(known)})", source=var)
    if dotted in paths and text and not os.path.isabs(text):
        raise ConfigError("a relative path: give an absolute one (the service's working "
                          "directory is not the configuration's)", field=dotted,
                          value=text, source=var)
    values[dotted] = _from_text(text, leaves[dotted], dotted, var, parsers.get(dotted))
    origins[dotted] = var


def _did_you_mean(dotted: str, leaves: Mapping[str, Any]) -> str | None:
    """The setting a mistyped or misplaced name most likely meant: the one leaf of that name in
    another section, else the closest spelling."""
    name = dotted.rsplit(".", 1)[-1]
    same = [n for n in leaves if n.rsplit(".", 1)[-1] == name]
    if len(same) == 1:
        return same[0]
    close = difflib.get_close_matches(dotted, list(leaves), n=1, cutoff=0.8)
    return close[0] if close else None


# -- one conversion -----------------------------------------------------------------------------

def _from_value(value: object, tp: Any, dotted: str, source: str) -> object:
    """A YAML or flag value, checked against the field's type."""
    kind, optional = _kind(tp)
    bad = ConfigError(f"expected {_describe(tp)}", field=dotted, value=value, source=source)
    if value is None:
        if optional:
            return None
        raise bad
    if kind is bool:
        if isinstance(value, bool):
            return value
    elif kind is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif kind is float:
        if isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
    elif kind is str:
        if isinstance(value, str | Path):
            return str(value)
        if isinstance(value, int | float) and not isinstance(value, bool):
            return str(value)
    elif typing.get_origin(kind) is tuple:
        if isinstance(value, str):
            return (value,)
        if isinstance(value, list | tuple) and all(isinstance(v, str) for v in value):
            return tuple(value)
    raise bad


def _from_text(text: str, tp: Any, dotted: str, source: str,
               parser: Callable[[str], object] | None) -> object:
    """An environment variable's text, converted by the field's type."""
    kind, optional = _kind(tp)
    word = text.strip().lower()
    if optional and word in _NONE:
        return None
    bad = ConfigError(f"expected {_describe(tp)}", field=dotted, value=text, source=source)
    if parser is not None:
        try:
            return parser(text)
        except ValueError as exc:
            raise ConfigError(str(exc), field=dotted, source=source) from exc
    if kind is bool:
        if word in _TRUE or word in _FALSE:
            return word in _TRUE
        raise bad
    if kind is int:
        if _INT.fullmatch(word) is None:
            raise bad
        if len(word.lstrip("+-")) > MAX_INT_DIGITS:
            raise ConfigError(f"an integer may have at most {MAX_INT_DIGITS} digits",
                              field=dotted, value=text, source=source)
        return int(word)
    if kind is float:
        if _INT.fullmatch(word) and len(word.lstrip("+-")) > MAX_INT_DIGITS:
            raise ConfigError(f"a number may have at most {MAX_INT_DIGITS} digits",
                              field=dotted, value=text, source=source)
        try:
            return float(word)
        except ValueError:
            raise bad from None
    if kind is str:
        return text
    if typing.get_origin(kind) is tuple:
        return tuple(p.strip() for p in text.split(",") if p.strip())
    raise bad


def _check_bounds(value: object, lo: float, hi: float, dotted: str, source: str) -> None:
    if value is None or not isinstance(value, int | float):
        return
    if not (math.isfinite(value) and lo <= value <= hi):
        shown = f"{lo}..{hi}" if isinstance(lo, int) else f"{lo:g}..{hi:g}"
        raise ConfigError(f"must be within {shown}", field=dotted, value=value, source=source)


# -- building -----------------------------------------------------------------------------------

def _build(start: Any, values: Mapping[str, object], origins: Mapping[str, str],
           within: str) -> Any:
    """``start`` with ``values`` set, section by section; the dataclasses' own checks run, and
    their errors say where the value came from."""
    changes: dict[str, object] = {}
    for f in dataclasses.fields(start):
        dotted = f"{within}.{f.name}" if within else f.name
        current = getattr(start, f.name)
        if dataclasses.is_dataclass(current) and not isinstance(current, type):
            if any(k.startswith(dotted + ".") for k in values):
                changes[f.name] = _build(current, values, origins, dotted)
        elif dotted in values:
            changes[f.name] = values[dotted]
    if not changes:
        return start
    try:
        return dataclasses.replace(start, **changes)
    except ConfigError as exc:
        dotted = f"{within}.{exc.field}" if within and exc.field else (exc.field or within)
        raise exc.located(origins.get(dotted, ""), section=within) from exc
    except (TypeError, ValueError) as exc:
        given = sorted({origins[k] for k in values if k.startswith(within) and k in origins})
        raise ConfigError(str(exc), field=within, source=", ".join(given)) from exc
