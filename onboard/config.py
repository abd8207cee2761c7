"""AgentConfig: the onboard agent's settings, from YAML with ``UAV_*`` environment overrides.

Sections nest (``policy``, ``battery``, ``link``); an override names the section and field in
upper case joined by a double underscore, e.g. ``UAV_POLICY__MAX_REPLANS=3``,
``UAV_LINK__CONNECT=udpin:0.0.0.0:14541``. Top-level fields have none: ``UAV_PERIOD_S``.

``link.gcs_system_id``/``link.gcs_component_id`` name the one GCS the agent trusts (255/195 by
default, the GCS daemon's own default): replan statuses and leg budgets from any other sender are
ignored, and replan requests are addressed to it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from missions.bounded import read_bounded, yaml_load
from missions.errors import MissionsError
from missions.mavlink.identity import (
    AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID, check_id,
)
from missions.scenario import DEFAULT_BATTERY, Scenario
from onboard.policy import PolicyConfig

ENV_PREFIX = "UAV_"

# The physical range of every number a config file or UAV_* variable may set, by dotted name.
# Programmatic callers (tests, benchmarks) may go beyond them, e.g. to switch a limit off.
FILE_BOUNDS: dict[str, tuple[float, float]] = {
    "period_s": (0.1, 3600.0),
    "seed": (0, 2**63 - 1),
    "link.system_id": (1, 255),
    "link.component_id": (1, 255),
    "link.gcs_system_id": (1, 255),
    "link.gcs_component_id": (1, 255),
    "battery.series_cells": (1, 14),
    "battery.parallel_cells": (1, 10),
    "battery.cell_capacity_ah": (0.1, 50.0),
    "battery.cell_cutoff_v": (2.0, 4.0),
    "battery.voltage_noise_v": (1e-4, 1.0),
    "battery.current_noise_a": (1e-3, 50.0),
    "policy.margin_frac": (0.0, 0.5),
    "policy.hysteresis_frac": (0.0, 0.5),
    "policy.max_replans": (0, 20),
    "policy.plan_timeout_s": (0.1, 3600.0),
    "policy.min_replan_interval_s": (0.0, 3600.0),
    "policy.home_margin_frac": (0.0, 1.0),
    "policy.resume_seq": (0, 65535),
}


CURRENT_FALLBACKS = ("model", "none")


class ConfigError(ValueError):
    """A bad configuration value, naming where it came from."""


@dataclass(frozen=True, slots=True, kw_only=True)
class LinkConfig:
    connect: str = "udpin:0.0.0.0:14540"
    gcs: str = ""  # empty: reach the GCS through the vehicle's router
    system_id: int = 1
    component_id: int = AGENT_COMPONENT_ID
    gcs_system_id: int = GCS_SYSTEM_ID  # the GCS the agent trusts and asks
    gcs_component_id: int = GCS_COMPONENT_ID

    def __post_init__(self) -> None:
        for name in ("system_id", "component_id", "gcs_system_id", "gcs_component_id"):
            try:
                check_id(getattr(self, name))
            except ValueError as exc:
                raise ConfigError(f"{name}: {exc}") from exc


@dataclass(frozen=True, slots=True, kw_only=True)
class BatteryConfig:
    """The pack; without a scenario, the shipped scenarios' (what the simulator and GCS fly)."""

    series_cells: int = DEFAULT_BATTERY.series_cells
    parallel_cells: int = DEFAULT_BATTERY.parallel_cells
    cell_capacity_ah: float = DEFAULT_BATTERY.cell_capacity_ah
    cell_cutoff_v: float = DEFAULT_BATTERY.cell_cutoff_v
    voltage_noise_v: float = 0.010
    current_noise_a: float = 0.20
    # When the autopilot measures no current (BATTERY_STATUS and SYS_STATUS say -1): "model"
    # takes it from the performance model at the measured voltage, "none" makes no health
    # assessment at all (the mission is still downloaded and verified).
    current_fallback: str = "model"

    def __post_init__(self) -> None:
        if self.series_cells < 1 or self.parallel_cells < 1:
            raise ConfigError("battery: series_cells and parallel_cells must be >= 1")
        if self.current_fallback not in CURRENT_FALLBACKS:
            raise ConfigError(f"battery.current_fallback must be one of "
                              f"{', '.join(CURRENT_FALLBACKS)}, got {self.current_fallback!r}")
        for name in ("cell_capacity_ah", "cell_cutoff_v", "voltage_noise_v", "current_noise_a"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"battery.{name} must be positive, got {value!r}")


@dataclass(frozen=True, slots=True, kw_only=True)
class AgentConfig:
    period_s: float = 10.0  # estimator and policy cadence, vehicle time
    seed: int = 0
    link: LinkConfig = field(default_factory=LinkConfig)
    battery: BatteryConfig = field(default_factory=BatteryConfig)
    policy: PolicyConfig = field(default_factory=PolicyConfig)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.period_s) and self.period_s > 0):
            raise ConfigError(f"period_s must be positive, got {self.period_s!r}")

    @staticmethod
    def from_scenario(scenario: Scenario, **changes: Any) -> AgentConfig:
        """Defaults with the scenario's margin, replan limit and pack layout."""
        spec = scenario.vehicle.battery
        base = AgentConfig()
        config = dataclasses.replace(
            base,
            battery=dataclasses.replace(
                base.battery, series_cells=spec.series_cells,
                parallel_cells=spec.parallel_cells, cell_capacity_ah=spec.cell_capacity_ah,
                cell_cutoff_v=spec.cell_cutoff_v),
            policy=dataclasses.replace(
                base.policy, margin_frac=scenario.replanning.agent_margin_frac,
                max_replans=scenario.replanning.max_replans),
        )
        return dataclasses.replace(config, **changes)


def load_config(path: Path | None = None, env: Mapping[str, str] | None = None) -> AgentConfig:
    """Defaults, then the YAML file's values, then ``UAV_*`` overrides from ``env``."""
    raw: dict[str, Any] = {}
    if path is not None:
        try:
            loaded = yaml_load(read_bounded(path).decode("utf-8"), file=str(path)) or {}
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
            raise ConfigError(f"{path}: cannot read config: {exc}") from exc
        except MissionsError as exc:
            raise ConfigError(str(exc)) from exc
        if not isinstance(loaded, dict):
            raise ConfigError(f"{path}: the config must be a mapping")
        raw = loaded
    for key, value in (env or {}).items():
        if not key.startswith(ENV_PREFIX):
            continue
        parts = key[len(ENV_PREFIX):].lower().split("__")
        target = raw
        for part in parts[:-1]:
            target = target.setdefault(part, {})
            if not isinstance(target, dict):
                raise ConfigError(f"{key}: {part} is not a section")
        try:
            target[parts[-1]] = yaml_load(value, file=key)
        except yaml.YAMLError as exc:
            raise ConfigError(f"{key}: not a YAML value: {exc}") from exc
        except MissionsError as exc:
            raise ConfigError(str(exc)) from exc
    return _build(AgentConfig, raw, "")


def _build(cls: type, raw: Mapping[str, Any], where: str) -> Any:
    fields = {f.name: f for f in dataclasses.fields(cls)}
    kwargs: dict[str, Any] = {}
    for name, value in raw.items():
        if name not in fields:
            raise ConfigError(f"{where}{name}: unknown setting")
        default = fields[name].default_factory() if fields[name].default_factory is not \
            dataclasses.MISSING else fields[name].default
        if dataclasses.is_dataclass(default):
            if not isinstance(value, Mapping):
                raise ConfigError(f"{where}{name}: must be a mapping, got {value!r}")
            kwargs[name] = _build(type(default), value, f"{where}{name}.")
        else:
            kwargs[name] = _coerce(value, default, f"{where}{name}")
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where.rstrip('.') or 'config'}: {exc}") from exc


def _coerce(value: Any, default: Any, where: str) -> Any:
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
    elif isinstance(default, int):
        if isinstance(value, int) and not isinstance(value, bool):
            return _in_range(value, where)
    elif isinstance(default, float):
        if isinstance(value, int | float) and not isinstance(value, bool):
            return _in_range(float(value), where)
    elif isinstance(default, str):
        return str(value)
    raise ConfigError(f"{where}: expected {type(default).__name__}, got {_short(value)!r}")


def _in_range(value: float, where: str) -> Any:
    lo, hi = FILE_BOUNDS[where]
    if not (math.isfinite(value) and lo <= value <= hi):
        shown = f"{lo}..{hi}" if isinstance(lo, int) else f"{lo:g}..{hi:g}"
        raise ConfigError(f"{where}: must be within {shown}, got {value!r}")
    return value


def _short(value: object) -> object:
    text = repr(value)
    return value if len(text) <= 60 else text[:57] + "..."
