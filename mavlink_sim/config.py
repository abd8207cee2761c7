"""The simulator's configuration: one frozen value built by the CLI (or a test) and passed down."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from missions.items import Flavour
from missions.scenario import Scenario
from missions.mavlink.signing import SigningKey
from mavlink_sim.endpoint.links import LinkSpec
from mavlink_sim.ports import COMPANION_PORT as COMPANION_PORT  # re-exported
from mavlink_sim.ports import GCS_PORT as GCS_PORT  # re-exported


@dataclass(frozen=True, slots=True, kw_only=True)
class SimConfig:
    scenario: Scenario
    seed: int = 0
    speedup: float = 1.0
    start_at_s: float | None = None  # fly headless to this flight time, then go live
    # Several vehicles: vehicle N starts (N - 1) * stagger_s earlier in its flight than
    # start_at_s, so the same scripted fault reaches the vehicles stagger_s apart in wall time.
    stagger_s: float = 0.0
    flavour: Flavour = Flavour.PX4
    autostart: bool = False
    vehicles: int = 1
    gcs_port: int = GCS_PORT
    companion_port: int = COMPANION_PORT
    links: tuple[str, ...] = ()  # replace the default GCS/companion links (one vehicle)
    log_path: Path | None = None
    outcome_path: Path | None = None
    until_s: float | None = None  # stop at this vehicle time
    exit_on_end: bool = False  # stop once every vehicle has landed or failed
    physics_dt_s: float = 0.1
    tick_s: float = 0.01
    gust_sigma_m_s: float = 0.3
    # MAVLink 2 signing: None runs unsigned; each link's spec carries its policy.
    signing_key: SigningKey | None = field(default=None, repr=False, compare=False)
    extra: dict[str, object] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        if not 1 <= self.vehicles <= 50:
            raise ValueError(f"vehicles must be 1..50, got {self.vehicles!r}")
        if self.vehicles > 1 and self.links:
            raise ValueError("--link is for one vehicle; several vehicles use the port defaults")
        if not (math.isfinite(self.speedup) and 0.01 <= self.speedup <= 10000):
            raise ValueError(f"speedup must be in 0.01..10000, got {self.speedup!r}")
        if self.start_at_s is not None and not (math.isfinite(self.start_at_s)
                                                and 0 <= self.start_at_s <= 4 * 3600):
            raise ValueError(f"start_at must be in 0..14400 s, got {self.start_at_s!r}")
        if not (math.isfinite(self.stagger_s) and self.stagger_s >= 0):
            raise ValueError(f"stagger must be >= 0 s, got {self.stagger_s!r}")
        if self.stagger_s and self.start_at_s is None:
            raise ValueError("stagger needs start_at (it staggers the starting points)")
        for name in ("gcs_port", "companion_port"):
            if not 1 <= getattr(self, name) <= 65535 - 50:
                raise ValueError(f"{name} out of range: {getattr(self, name)!r}")
        if not (math.isfinite(self.physics_dt_s) and 0.001 <= self.physics_dt_s <= 1.0):
            raise ValueError(f"physics_dt_s must be in 0.001..1, got {self.physics_dt_s!r}")
        for url in self.links:
            LinkSpec.parse(url, name="check")

    def system_ids(self) -> list[int]:
        return list(range(1, self.vehicles + 1))

    def start_at_for(self, system_id: int) -> float | None:
        """Where vehicle ``system_id`` goes live: start_at_s, staggered, never before take-off."""
        if self.start_at_s is None:
            return None
        return max(self.start_at_s - (system_id - 1) * self.stagger_s, 0.0)

    def link_specs(self, system_id: int) -> list[LinkSpec]:
        """GCS on 14550, companion on 14540 (14540 + sysid with several vehicles)."""
        if self.links:
            return [LinkSpec.parse(u, name=f"link{k}") for k, u in enumerate(self.links)]
        companion = self.companion_port + (system_id if self.vehicles > 1 else 0)
        return [LinkSpec(name="gcs", mode="udpout", host="127.0.0.1", port=self.gcs_port),
                LinkSpec(name="companion", mode="udpout", host="127.0.0.1", port=companion)]
