"""`mavlink-sim run`'s settings, in the one convention every uav-replan service follows
(missions.settings): the defaults, then a YAML file (``--config``, its own keys or a ``sim:``
section of a shared file), then ``UAV_SIM_*`` variables, then the flags. A variable of another
service's prefix is ignored; an unknown ``UAV_SIM_*`` one is exit 2 naming it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from mavlink_sim.ports import COMPANION_PORT, GCS_PORT
from missions.flavour import Flavour
from missions.logs import LOG_FORMATS
from missions.settings import ConfigError, load_settings

ENV_PREFIX = "UAV_SIM_"
SECTION = "sim"
EXAMPLE = Path(__file__).resolve().parent / "data" / "sim.example.yaml"  # every setting

__all__ = ["FILE_BOUNDS", "ConfigError", "SimSettings", "load_sim_settings"]

# The range of every number a file, UAV_SIM_* variable or flag may set.
FILE_BOUNDS: dict[str, tuple[float, float]] = {
    "speedup": (0.01, 10000.0),
    "start_at_s": (0.0, 86400.0),
    "stagger_s": (0.0, 3600.0),
    "seed": (0, 2**63 - 1),
    "vehicles": (1, 50),
    "gcs_port": (1, 65535),
    "companion_port": (1, 65535),
    "until_s": (0.0, 86400.0),
    "gust_sigma_m_s": (0.0, 20.0),
}


@dataclass(frozen=True, slots=True, kw_only=True)
class SimSettings:
    scenario: str = "default"  # a shipped scenario's name or a YAML file
    speedup: float = 1.0
    start_at_s: float | None = None  # fly headless to this flight time, then go live
    stagger_s: float = 0.0
    seed: int = 0
    flavour: str = Flavour.PX4.value
    autostart: bool = False
    vehicles: int = 1
    gcs_port: int = GCS_PORT
    companion_port: int = COMPANION_PORT
    links: tuple[str, ...] = ()  # replace the default GCS and companion links
    until_s: float | None = None
    exit_on_end: bool = False
    gust_sigma_m_s: float = 0.3
    log_format: str = "auto"

    def __post_init__(self) -> None:
        if self.flavour not in {f.value for f in Flavour}:
            raise ConfigError("px4 or ardupilot", field="flavour", value=self.flavour)
        if self.log_format not in LOG_FORMATS:
            raise ConfigError(f"one of {', '.join(LOG_FORMATS)}", field="log_format",
                              value=self.log_format)


def load_sim_settings(path: Path | None, environ: Mapping[str, str], *,
                      flags: Mapping[str, tuple[str, object]] | None = None) -> SimSettings:
    """Defaults < the file at ``path`` < ``UAV_SIM_*`` in ``environ`` < ``flags``; every number
    within FILE_BOUNDS."""
    return load_settings(SimSettings, prefix=ENV_PREFIX, section=SECTION, path=path,
                         environ=environ, flags=flags, bounds=FILE_BOUNDS)
