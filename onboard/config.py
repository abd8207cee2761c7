"""AgentConfig: the onboard agent's settings, read the one way every service's are
(missions/settings.py): defaults (or the ``--scenario``'s) < YAML file (``--config``) <
``UAV_AGENT_*`` environment < flags.

Sections nest (``policy``, ``battery``, ``link``); a variable names the section and field in
upper case joined by a double underscore, e.g. ``UAV_AGENT_POLICY__MAX_REPLANS=3``,
``UAV_AGENT_LINK__CONNECT=udpin:0.0.0.0:14541``; top-level fields have none:
``UAV_AGENT_PERIOD_S``. A file holds the fields at top level or under an ``agent:`` key.
onboard/data/agent.example.yaml lists every setting with its default.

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

from missions.logs import LOG_FORMATS
from missions.mavlink.connection import check_url
from missions.mavlink.identity import (
    AGENT_COMPONENT_ID, GCS_COMPONENT_ID, GCS_SYSTEM_ID, check_id,
)
from missions.mavlink.peers import BadPeerSetting, check_configured
from missions.scenario import DEFAULT_BATTERY, Scenario
from missions.settings import ConfigError, load_settings
from onboard.policy import PolicyConfig

ENV_PREFIX = "UAV_AGENT_"
SECTION = "agent"  # a shared YAML file's key for these settings
EXAMPLE = Path(__file__).resolve().parent / "data" / "agent.example.yaml"  # every setting

__all__ = ["AgentConfig", "ConfigError", "FILE_BOUNDS", "load_config"]

# The physical range of every number a config file, UAV_AGENT_* variable or flag may set, by
# dotted name.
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
    "policy.min_plan_wait_wall_s": (0.0, 3600.0),
    "policy.min_replan_interval_s": (0.0, 3600.0),
    "policy.home_margin_frac": (0.0, 1.0),
    "policy.resume_seq": (0, 65535),
}


CURRENT_FALLBACKS = ("model", "none")


@dataclass(frozen=True, slots=True, kw_only=True)
class LinkConfig:
    connect: str = "udpin:0.0.0.0:14540"
    gcs: str = ""  # empty: reach the GCS through the vehicle's router
    system_id: int = 1
    component_id: int = AGENT_COMPONENT_ID
    gcs_system_id: int = GCS_SYSTEM_ID  # the GCS the agent trusts and asks
    gcs_component_id: int = GCS_COMPONENT_ID
    # Whom a listening link answers besides correct signers (signed links) or, unsigned, its
    # autopilot and its GCS: HOST:PORT addresses, and SYSID:COMPID identities (0: any).
    peers: tuple[str, ...] = ()
    trusted: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in ("system_id", "component_id", "gcs_system_id", "gcs_component_id"):
            try:
                check_id(getattr(self, name))
            except ValueError as exc:
                raise ConfigError(str(exc), field=name) from exc
        try:
            check_configured(peers=self.peers, trusted=self.trusted)
        except BadPeerSetting as exc:
            raise ConfigError(str(exc), field=exc.field, value=exc.value) from exc
        for name in ("connect", "gcs"):
            url = getattr(self, name)
            if url or name == "connect":
                try:
                    check_url(url)
                except ValueError as exc:
                    raise ConfigError(str(exc), field=name) from exc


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
        for name in ("series_cells", "parallel_cells"):
            if getattr(self, name) < 1:
                raise ConfigError("must be >= 1", field=name, value=getattr(self, name))
        if self.current_fallback not in CURRENT_FALLBACKS:
            raise ConfigError(f"must be one of {', '.join(CURRENT_FALLBACKS)}",
                              field="current_fallback", value=self.current_fallback)
        for name in ("cell_capacity_ah", "cell_cutoff_v", "voltage_noise_v", "current_noise_a"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError("must be positive", field=name, value=value)


@dataclass(frozen=True, slots=True, kw_only=True)
class AgentConfig:
    period_s: float = 10.0  # estimator and policy cadence, vehicle time
    seed: int = 0
    log_format: str = "auto"  # text, journal (no timestamps) or auto (journal under systemd)
    link: LinkConfig = field(default_factory=LinkConfig)
    battery: BatteryConfig = field(default_factory=BatteryConfig)
    policy: PolicyConfig = field(default_factory=PolicyConfig)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.period_s) and self.period_s > 0):
            raise ConfigError("must be positive", field="period_s", value=self.period_s)
        if self.log_format not in LOG_FORMATS:
            raise ConfigError(f"one of {', '.join(LOG_FORMATS)}", field="log_format",
                              value=self.log_format)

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


def load_config(path: Path | None = None, env: Mapping[str, str] | None = None, *,
                flags: Mapping[str, tuple[str, object]] | None = None,
                base: AgentConfig | None = None) -> AgentConfig:
    """``base`` (the defaults), then the YAML file's values, then ``UAV_AGENT_*`` variables from
    ``env``, then ``flags`` (dotted setting -> (the flag's spelling, its value or None)); every
    number a file, variable or flag sets within FILE_BOUNDS."""
    return load_settings(AgentConfig, prefix=ENV_PREFIX, section=SECTION, path=path,
                         environ=env, flags=flags, base=base, bounds=FILE_BOUNDS)
