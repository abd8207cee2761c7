"""Round-trip time and retransmission timeout of one link, after RFC 6298. Pure: no clock.

``RttEstimate`` holds the smoothed round-trip time (SRTT) and its mean deviation (RTTVAR). A
measurement R updates them as RFC 6298 section 2 does: the first one sets SRTT = R and
RTTVAR = R / 2; each later one sets RTTVAR = (1 - 1/4) RTTVAR + 1/4 |SRTT - R|, then
SRTT = (1 - 1/8) SRTT + 1/8 R. The retransmission timeout is SRTT + max(G, 4 RTTVAR), kept within
``min_rto_s``..``max_rto_s``, and ``initial_rto_s`` until the first measurement. Each timeout
doubles it (``backed_off``), at most ``max_backoffs`` times and never past ``max_rto_s``, until
the next valid measurement, or until an answer to a repeated message comes within the
timeout without back-off of its last copy (``settled``). Callers take measurements only from
exchanges that were not retransmitted (Karn's algorithm): the answer to a repeated message does
not say which copy it answers. A back-off that ends only on such evidence is what lets a
timeout that has become too short grow again; one that ended at every answer could stay too
short for ever.

Every value is immutable; ``sampled`` and ``backed_off`` return the next estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

ALPHA = 1.0 / 8.0
BETA = 1.0 / 4.0
K = 4.0


@dataclass(frozen=True, slots=True, kw_only=True)
class RttSettings:
    """Bounds of the retransmission timeout, in seconds.

    ``initial_rto_s`` is RFC 6298's 1 s. ``min_rto_s`` is below RFC 6298's 1 s so that a fast
    link (a wire, loopback) recovers a lost frame in tens of milliseconds; a slow link's own
    measurements keep its timeout above its round trip. ``max_rto_s`` stays below PX4's 5 s
    mission-protocol timeout, so a backed-off retry still reaches a vehicle that is waiting.
    ``granularity_s`` is the G of RFC 6298: the least margin over SRTT. ``max_backoffs`` bounds
    the doubling at 2**2 = 4 times the measured timeout: under random loss of a third of all
    frames, a third of the retries of one item are lost too, and an unbounded doubling would
    spend most of a transfer waiting.
    """

    initial_rto_s: float = 1.0
    min_rto_s: float = 0.01
    max_rto_s: float = 3.0
    granularity_s: float = 0.01
    max_backoffs: int = 2

    def __post_init__(self) -> None:
        if self.max_backoffs < 0:
            raise ValueError(f"RttSettings.max_backoffs: must be >= 0 (got {self.max_backoffs!r})")
        for f in fields(self):
            if f.name == "max_backoffs":
                continue
            value = getattr(self, f.name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"RttSettings.{f.name}: must be > 0 (got {value!r})")
        if not self.min_rto_s <= self.initial_rto_s <= self.max_rto_s:
            raise ValueError(
                "RttSettings: need min_rto_s <= initial_rto_s <= max_rto_s (got "
                f"{self.min_rto_s!r}, {self.initial_rto_s!r}, {self.max_rto_s!r})")


@dataclass(frozen=True, slots=True, kw_only=True)
class RttEstimate:
    settings: RttSettings = field(default_factory=RttSettings)
    srtt_s: float = math.nan  # nan until the first measurement
    rttvar_s: float = math.nan
    backoffs: int = 0  # timeouts since the last valid measurement
    samples: int = 0

    @property
    def measured(self) -> bool:
        return self.samples > 0

    @property
    def round_trip_s(self) -> float:
        """The best guess of one round trip: SRTT, or the initial timeout before any sample."""
        return self.srtt_s if self.measured else self.settings.initial_rto_s

    @property
    def base_rto_s(self) -> float:
        """The timeout without back-off: SRTT + max(G, 4 RTTVAR) within the bounds."""
        s = self.settings
        if self.measured:
            base = self.srtt_s + max(s.granularity_s, K * self.rttvar_s)
        else:
            base = s.initial_rto_s
        return min(max(base, s.min_rto_s), s.max_rto_s)

    @property
    def rto_s(self) -> float:
        """How long to wait for an answer before sending again."""
        s = self.settings
        return min(self.base_rto_s * 2.0 ** min(self.backoffs, s.max_backoffs), s.max_rto_s)

    def sampled(self, rtt_s: float) -> RttEstimate:
        """With one more measurement of a round trip (a negative or non-finite one is ignored)."""
        if not (math.isfinite(rtt_s) and rtt_s >= 0.0):
            return self
        if not self.measured:
            return replace(self, srtt_s=rtt_s, rttvar_s=rtt_s / 2.0, backoffs=0, samples=1)
        rttvar = (1.0 - BETA) * self.rttvar_s + BETA * abs(self.srtt_s - rtt_s)
        srtt = (1.0 - ALPHA) * self.srtt_s + ALPHA * rtt_s
        return replace(self, srtt_s=srtt, rttvar_s=rttvar, backoffs=0,
                       samples=self.samples + 1)

    def settled(self) -> RttEstimate:
        """After an answer to a repeated message that came within ``base_rto_s`` of the last
        copy: no measurement (Karn), but the timeout without back-off is evidently long enough,
        so the back-off ends."""
        return self if self.backoffs == 0 else replace(self, backoffs=0)

    def backed_off(self) -> RttEstimate:
        """After a timeout: the next wait is twice as long (up to ``max_backoffs`` doublings and
        ``max_rto_s``)."""
        if self.rto_s >= self.settings.max_rto_s or self.backoffs >= self.settings.max_backoffs:
            return self
        return replace(self, backoffs=self.backoffs + 1)


def transfer_time_s(items: int, round_trip_s: float) -> float:
    """How long an upload of ``items`` mission items with its readback takes without loss over
    a link whose round trip is ``round_trip_s``: the 2 ``items`` + 4 round trips of both
    transfers (MISSION_COUNT, each item, the ACK; the REQUEST_LIST, each item). An unknown
    round trip (nan) counts as none."""
    trip_s = round_trip_s if math.isfinite(round_trip_s) and round_trip_s > 0.0 else 0.0
    return (2 * max(items, 0) + 4) * trip_s


def transfer_budget_s(items: int, round_trip_s: float, *, floor_s: float = 0.0) -> float:
    """The time to allow for that upload and readback: ``floor_s`` plus twice
    ``transfer_time_s``. The factor 2 leaves room for the retries loss costs; the floor covers
    what does not scale with the round trip, such as the vehicle's own re-request period."""
    return floor_s + 2.0 * transfer_time_s(items, round_trip_s)
