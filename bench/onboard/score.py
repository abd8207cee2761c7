"""The onboard benchmark's scoring (pure): flight outcomes in, the JSON summary out.

The flight driver is ``bench.onboard.flights`` (it flies the simulator, which ``onboard`` may
not import; ``onboard bench`` loads it by name); this module only turns what it measured into
the report.
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass

from missions.scenario import FaultType

EOD_TOLERANCE_FRAC = 0.10
EOD_TOLERANCE_MIN_S = 60.0
DETECTION_LIMIT_S = 30.0


@dataclass(frozen=True, slots=True, kw_only=True)
class FlightOutcome:
    """One benchmark flight. Times are vehicle time; NaN where not applicable."""

    fault_type: FaultType | None
    past_flights: int
    onset_s: float = math.nan
    true_magnitude: float = math.nan
    detected_type: FaultType | None = None  # the first fault isolated at or after the onset
    detected_s: float = math.nan
    detected_magnitude: float = math.nan
    predicted_eod_s: float = math.nan  # the prediction made at fault + 60 s
    predicted_at_s: float = math.nan
    true_eod_s: float = math.nan
    false_alarm: bool = False  # fault-free flights: any fault flag or policy trigger


def eod_within_tolerance(outcome: FlightOutcome) -> bool:
    """Error within 10 % of the true time left at the prediction, or 60 s if that is larger."""
    left = outcome.true_eod_s - outcome.predicted_at_s
    allowed = max(EOD_TOLERANCE_FRAC * left, EOD_TOLERANCE_MIN_S)
    return abs(outcome.predicted_eod_s - outcome.true_eod_s) <= allowed


def summarise(outcomes: list[FlightOutcome], *, cycle_ms: list[float]) -> dict[str, object]:
    """The JSON object ``onboard bench --json`` writes (its keys are the benchmark's contract)."""
    faults: dict[str, object] = {}
    for kind in FaultType:
        runs = [o for o in outcomes if o.fault_type is kind]
        detected = [o for o in runs if o.detected_type is not None]
        correct = [o for o in detected if o.detected_type is kind]
        faults[kind.value] = {
            "runs": len(runs),
            "detected": len(detected),
            "isolated_correctly": len(correct),
            "detection_delay_s_median": _median([o.detected_s - o.onset_s for o in detected]),
            "magnitude_error_rel_median": _median([
                abs(o.detected_magnitude - o.true_magnitude) / abs(o.true_magnitude)
                for o in correct if o.true_magnitude]),
            "eod_error_s_median": _median([abs(o.predicted_eod_s - o.true_eod_s) for o in runs]),
            "true_eod_s_median": _median([o.true_eod_s for o in runs]),
        }
    by_age: dict[str, float | None] = {}
    faulty = [o for o in outcomes if o.fault_type is not None]
    for low in sorted({10 * (o.past_flights // 10) for o in faulty}):
        errors = [abs(o.predicted_eod_s - o.true_eod_s) for o in faulty
                  if low <= o.past_flights < low + 10]
        by_age[f"{low}-{low + 9}"] = _median(errors)
    free = [o for o in outcomes if o.fault_type is None]
    return {
        "faults": faults,
        "eod_error_s_by_age": by_age,
        "fault_free": {"flights": len(free), "false_alarms": sum(o.false_alarm for o in free)},
        "cycle_ms_median": _median(cycle_ms),
    }


def _median(values: list[float]) -> float | None:
    finite = [v for v in values if math.isfinite(v)]
    return float(statistics.median(finite)) if finite else None
