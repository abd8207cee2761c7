"""`gcs serve` / `gcs upload` settings: defaults < YAML file (``--config``) < UAV_* env < flags.

The YAML file holds the field names below at top level (or under a ``gcs:`` key); every env var
is ``UAV_`` plus the field name in capitals (``UAV_CONNECT`` takes comma-separated URLs; a serial
``DEVICE,BAUD`` keeps its comma).
The GCS speaks as ``system_id``/``component_id``: 255/195 (MAV_COMP_ID_PATHPLANNER) by default,
never QGroundControl's 255/190 (see ``missions/mavlink/identity.py``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path

import yaml

from gcs.link.connection import check_url, split_urls
from gcs.solvers import SOLVERS
from missions.bounded import read_bounded, yaml_load
from missions.errors import MissionsError
from missions.items import Flavour
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID, check_id

EXECUTORS = ("process", "thread")


class ConfigError(MissionsError):
    """A bad setting: names where it came from, the field and the value (exit 2)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class GcsConfig:
    connect: tuple[str, ...] = ("udpin:0.0.0.0:14550",)
    system_id: int = GCS_SYSTEM_ID
    component_id: int = GCS_COMPONENT_ID
    scenario: str = "default"  # the environment and vehicle this GCS plans for
    solver: str = "ga"
    mods: str = "ABCD"
    seed: int = 0
    deadline_s: float | None = None  # None: the scenario's (1.5 s by default)
    margin_frac: float | None = None  # None: the scenario's gcs_margin_frac
    round_trip_s: float | None = None  # None: the scenario's
    flavour: str | None = None  # None: from the vehicle's heartbeat (ArduPilot or PX4)
    workers: int = 2
    executor: str = "process"
    state_dir: str = "out/gcs"
    heartbeat_period_s: float = 1.0
    vehicle_timeout_s: float = 3.0
    ack_timeout_s: float = 1.5
    item_timeout_s: float = 0.25
    max_retries: int = 5

    def __post_init__(self) -> None:
        if not self.connect:
            raise ConfigError("connect: at least one URL is needed")
        for url in self.connect:
            try:
                check_url(url)
            except ValueError as exc:
                raise ConfigError(f"connect: {exc}") from exc
        for name in ("system_id", "component_id"):
            try:
                check_id(getattr(self, name))
            except ValueError as exc:
                raise ConfigError(f"{name}: {exc}") from exc
        if self.solver not in SOLVERS:
            raise ConfigError(f"solver: one of {', '.join(SOLVERS)} (got {self.solver!r})")
        if self.executor not in EXECUTORS:
            raise ConfigError(f"executor: one of {', '.join(EXECUTORS)} (got {self.executor!r})")
        if self.flavour is not None and self.flavour not in {f.value for f in Flavour}:
            raise ConfigError(f"flavour: px4 or ardupilot (got {self.flavour!r})")
        if self.margin_frac is not None and not 0 <= self.margin_frac < 1:
            raise ConfigError(f"margin_frac: must be in [0, 1) (got {self.margin_frac!r})")
        if self.workers < 1:
            raise ConfigError(f"workers: must be >= 1 (got {self.workers!r})")
        for name in ("deadline_s", "round_trip_s", "heartbeat_period_s", "vehicle_timeout_s",
                     "ack_timeout_s", "item_timeout_s"):
            value = getattr(self, name)
            positive = name != "round_trip_s"
            if value is not None and not (math.isfinite(value) and (value > 0 if positive else value >= 0)):
                raise ConfigError(f"{name}: must be {'> 0' if positive else '>= 0'} (got {value!r})")

    def replace(self, **changes: object) -> GcsConfig:
        """A copy with the given (non-None) settings changed; flags use this."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})  # type: ignore[arg-type]


_FIELDS = {f.name: f for f in fields(GcsConfig)}


def _coerce(name: str, value: object, where: str) -> object:
    kind = str(_FIELDS[name].type)
    try:
        if name == "connect":
            if isinstance(value, str):
                return split_urls(value)
            if isinstance(value, list | tuple) and all(isinstance(u, str) for u in value):
                return tuple(value)
            raise TypeError("a URL or a list of URLs")
        if value is None:
            if "None" in kind:
                return None
            raise TypeError("a value")
        if kind.startswith("int"):
            if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
                raise TypeError("an integer")
            return int(value)  # type: ignore[call-overload]
        if kind.startswith("float"):
            if isinstance(value, bool):
                raise TypeError("a number")
            return float(value)  # type: ignore[arg-type]
        if isinstance(value, str) and value.lower() in ("", "none", "null") and "None" in kind:
            return None
        return str(value)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: {name}: expected {exc if isinstance(exc, TypeError) else 'a ' + kind} "
                          f"(got {value!r})") from exc


def _from_mapping(data: Mapping[str, object], where: str) -> dict[str, object]:
    out = {}
    for key, value in data.items():
        if key not in _FIELDS:
            known = ", ".join(sorted(_FIELDS))
            raise ConfigError(f"{where}: unknown setting {key!r} (known: {known})")
        out[key] = _coerce(key, value, where)
    return out


def load_config(path: Path | None = None, environ: Mapping[str, str] | None = None) -> GcsConfig:
    settings: dict[str, object] = {}
    if path is not None:
        try:
            raw = yaml_load(read_bounded(path).decode("utf-8"), file=str(path))
        except OSError as exc:
            raise ConfigError(f"{path}: cannot read: {exc.strerror}") from exc
        except UnicodeDecodeError as exc:
            raise ConfigError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
        except yaml.YAMLError as exc:
            raise ConfigError(f"{path}: not YAML: {exc}") from exc
        if isinstance(raw, dict) and isinstance(raw.get("gcs"), dict):
            raw = raw["gcs"]
        if raw is not None and not isinstance(raw, dict):
            raise ConfigError(f"{path}: expected a mapping of settings")
        settings.update(_from_mapping(raw or {}, str(path)))
    env = environ or {}
    for name in _FIELDS:
        var = f"UAV_{name.upper()}"
        if var in env:
            settings.update(_from_mapping({name: env[var]}, var))
    try:
        return GcsConfig(**settings)  # type: ignore[arg-type]
    except ConfigError as exc:
        where = f"{path}: " if path is not None else ""
        raise ConfigError(f"{where}{exc}") from exc
