"""What the GCS daemon tells the operator (pure): STATUSTEXT from a replan decision.

QGroundControl lists and speaks STATUSTEXT, so the daemon says in a few words what it decided
about a vehicle's replan: the request and its fault, the new plan (its reward against what the
rest of the original mission was worth, and the flight time expected at landing, else its size),
or why there is no plan or the request was refused. The messages go to the vehicle's link.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from missions.mavlink.replan import ReplanFault, ReplanReason
from missions.mavlink.statustext import OperatorText, Severity, operator_texts

_FAULTS = {ReplanFault.NONE: "battery short",
           ReplanFault.CELL_LOSS: "fault cell loss",
           ReplanFault.PARASITIC_LOAD: "fault parasitic load",
           ReplanFault.SPEED_LOSS: "fault speed loss",
           ReplanFault.RUL_SHORT: "battery short"}


@dataclass(frozen=True, slots=True, kw_only=True)
class Received:
    request_id: int
    fault_type: int  # a ReplanFault (UAV_REPLAN_FAULT_TYPE)
    fault_magnitude: float


@dataclass(frozen=True, slots=True, kw_only=True)
class Uploaded:
    request_id: int
    reward: float
    original_reward: float  # what the original mission still ahead was worth (nan: unknown)
    time_left_s: float  # flight time expected at landing (nan: unknown)
    item_count: int


@dataclass(frozen=True, slots=True, kw_only=True)
class NoPlan:
    request_id: int
    reason: ReplanReason
    detail: str = ""


@dataclass(frozen=True, slots=True, kw_only=True)
class Refused:
    request_id: int
    reason: ReplanReason
    detail: str = ""


Decision = Received | Uploaded | NoPlan | Refused


def _num(value: float) -> str:
    return f"{value:.0f}" if math.isfinite(value) else "?"


def _fault(r: Received) -> str:
    what = _FAULTS.get(r.fault_type, f"fault type {r.fault_type}")
    if (r.fault_type == ReplanFault.RUL_SHORT and math.isfinite(r.fault_magnitude)
            and r.fault_magnitude >= 1):
        what = f"battery {r.fault_magnitude:.0f} s short"
    return what


def _reason(reason: ReplanReason) -> str:
    return reason.name.lower().replace("_", " ")


def operator_messages(decision: Decision) -> tuple[OperatorText, ...]:
    """The STATUSTEXT for one decision: each at most 50 bytes, the first saying it all."""
    if isinstance(decision, Received):
        return operator_texts(Severity.NOTICE, f"GCS: replan {decision.request_id} received, "
                                               f"{_fault(decision)}")
    if isinstance(decision, Uploaded):
        orig = decision.original_reward
        was = f" (orig {_num(orig)})" if math.isfinite(orig) else ""
        left = (f"{decision.time_left_s:.0f} s left" if math.isfinite(decision.time_left_s)
                else f"{decision.item_count} items")
        return operator_texts(Severity.NOTICE, f"GCS plan {decision.request_id}: reward "
                                               f"{_num(decision.reward)}{was}, {left}")
    verdict = "no plan" if isinstance(decision, NoPlan) else "refused"
    head = f"GCS: replan {decision.request_id} {verdict}: {_reason(decision.reason)}"
    detail = (f"GCS: {decision.detail}",) if decision.detail else ()
    return operator_texts(Severity.WARNING, head, *detail)
