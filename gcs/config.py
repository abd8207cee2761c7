"""`gcs serve` / `gcs upload` / `gcs start` settings, read the one way every service's are
(missions/settings.py): defaults < YAML file (``--config``) < ``UAV_GCS_*`` environment < flags.

The YAML file holds the field names below at top level (or under a ``gcs:`` key); every
variable is ``UAV_GCS_`` plus the field name in capitals (``UAV_GCS_CONNECT`` takes
comma-separated URLs; a serial ``DEVICE,BAUD`` keeps its comma). gcs/data/gcs.example.yaml
lists every setting with its default.
The GCS speaks as ``system_id``/``component_id``: 255/195 (MAV_COMP_ID_PATHPLANNER) by default,
never QGroundControl's 255/190 (see ``missions/mavlink/identity.py``).
``state_dir`` empty: ``$XDG_STATE_HOME/uav-replan/gcs`` (``~/.local/state/uav-replan/gcs``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from gcs.link.connection import check_url, split_urls
from gcs.solvers import DEFAULT_SOLVER, SOLVERS
from missions.items import Flavour
from missions.logs import LOG_FORMATS
from missions.mavlink.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID, check_id
from missions.mavlink.peers import BadPeerSetting, check_configured
from missions.settings import ConfigError, load_settings, state_home

ENV_PREFIX = "UAV_GCS_"
SECTION = "gcs"  # a shared YAML file's key for these settings
EXAMPLE = Path(__file__).resolve().parent / "data" / "gcs.example.yaml"  # every setting
STATE_SUBDIR = "gcs"  # under state_home()

__all__ = ["ConfigError", "FILE_BOUNDS", "GcsConfig", "load_config"]

# The range of every number a config file, UAV_GCS_* variable or flag may set. Programmatic
# callers (tests, benchmarks) may go beyond them.
FILE_BOUNDS: dict[str, tuple[float, float]] = {
    "system_id": (1, 255),
    "component_id": (1, 255),
    "seed": (0, 2**63 - 1),
    "deadline_s": (0.05, 600.0),
    "margin_frac": (0.0, 0.5),
    "round_trip_s": (0.0, 600.0),
    "workers": (1, 64),
    "heartbeat_period_s": (0.1, 60.0),
    "vehicle_timeout_s": (0.5, 600.0),
    "initial_rto_s": (0.01, 60.0),
    "min_rto_s": (0.001, 60.0),
    "max_rto_s": (0.01, 600.0),
    "upload_timeout_s": (1.0, 3600.0),
}

EXECUTORS = ("process", "thread")


@dataclass(frozen=True, slots=True, kw_only=True)
class GcsConfig:
    connect: tuple[str, ...] = ("udpin:0.0.0.0:14550",)
    system_id: int = GCS_SYSTEM_ID
    component_id: int = GCS_COMPONENT_ID
    scenario: str = "default"  # the environment and vehicle this GCS plans for
    solver: str = DEFAULT_SOLVER
    mods: str = "ABCD"
    seed: int = 0
    deadline_s: float | None = None  # None: the scenario's (1.5 s by default)
    margin_frac: float | None = None  # None: the scenario's gcs_margin_frac
    round_trip_s: float | None = None  # None: the scenario's
    flavour: str | None = None  # None: from the vehicle's heartbeat (ArduPilot or PX4)
    workers: int = 2
    executor: str = "process"
    state_dir: str = ""  # empty: state_home()/gcs; relative in a file: against its folder
    log_format: str = "auto"  # text, journal (no timestamps) or auto (journal under systemd)
    heartbeat_period_s: float = 1.0
    vehicle_timeout_s: float = 3.0
    # Mission-protocol waits: the retransmission timeout measured on each vehicle's link
    # (missions/mavlink/rtt.py), initial_rto_s until the first round trip is measured, kept
    # within min_rto_s..max_rto_s and doubled (at most twice) on timeouts. A replan's upload
    # ends at its service deadline; `gcs upload` after upload_timeout_s.
    initial_rto_s: float = 1.0
    min_rto_s: float = 0.01
    max_rto_s: float = 3.0
    upload_timeout_s: float = 120.0
    # Whom a listening link answers besides those that authenticated (signed links) or whose
    # identity it trusts (unsigned: autopilots x:1, agents x:191, ground stations x:190):
    peers: tuple[str, ...] = ()  # HOST:PORT, always answered
    trusted: tuple[str, ...] = ()  # SYSID:COMPID (0: any), also answered on unsigned links

    def __post_init__(self) -> None:
        if not self.connect:
            raise ConfigError("at least one URL is needed", field="connect", value=self.connect)
        for url in self.connect:
            try:
                check_url(url)
            except ValueError as exc:
                raise ConfigError(str(exc), field="connect") from exc
        for name in ("system_id", "component_id"):
            try:
                check_id(getattr(self, name))
            except ValueError as exc:
                raise ConfigError(str(exc), field=name) from exc
        choices = (("solver", SOLVERS), ("executor", EXECUTORS), ("log_format", LOG_FORMATS))
        for name, allowed in choices:
            if getattr(self, name) not in allowed:
                raise ConfigError(f"one of {', '.join(allowed)}", field=name,
                                  value=getattr(self, name))
        if self.flavour is not None and self.flavour not in {f.value for f in Flavour}:
            raise ConfigError("px4 or ardupilot", field="flavour", value=self.flavour)
        if self.margin_frac is not None and not 0 <= self.margin_frac < 1:
            raise ConfigError("must be in [0, 1)", field="margin_frac", value=self.margin_frac)
        if self.workers < 1:
            raise ConfigError("must be >= 1", field="workers", value=self.workers)
        for name in ("deadline_s", "round_trip_s", "heartbeat_period_s", "vehicle_timeout_s",
                     "initial_rto_s", "min_rto_s", "max_rto_s", "upload_timeout_s"):
            value = getattr(self, name)
            positive = name != "round_trip_s"
            if value is not None and not (math.isfinite(value)
                                          and (value > 0 if positive else value >= 0)):
                raise ConfigError(f"must be {'> 0' if positive else '>= 0'}", field=name,
                                  value=value)
        try:
            check_configured(peers=self.peers, trusted=self.trusted)
        except BadPeerSetting as exc:
            raise ConfigError(str(exc), field=exc.field, value=exc.value) from exc
        if not self.min_rto_s <= self.initial_rto_s <= self.max_rto_s:
            raise ConfigError(f"must lie within min_rto_s {self.min_rto_s:g} .. max_rto_s "
                              f"{self.max_rto_s:g}", field="initial_rto_s",
                              value=self.initial_rto_s)

    def state_path(self) -> Path:
        """Where the uploaded missions are recorded: ``state_dir``, or the default under
        ``$XDG_STATE_HOME`` (missions.settings.state_home)."""
        return Path(self.state_dir) if self.state_dir else state_home() / STATE_SUBDIR

    def replace(self, **changes: object) -> GcsConfig:
        """A copy with the given (non-None) settings changed; flags use this."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})  # type: ignore[arg-type]


def load_config(path: Path | None = None, environ: Mapping[str, str] | None = None, *,
                flags: Mapping[str, tuple[str, object]] | None = None) -> GcsConfig:
    """Defaults, then the file at ``path``, then ``UAV_GCS_*`` in ``environ``, then ``flags``
    (setting -> (the flag's spelling, its value or None)); every number they set within
    FILE_BOUNDS."""
    return load_settings(GcsConfig, prefix=ENV_PREFIX, section=SECTION, path=path,
                         environ=environ, flags=flags, env_parsers={"connect": split_urls},
                         paths=("state_dir",), bounds=FILE_BOUNDS)
