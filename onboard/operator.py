"""What the agent tells the operator (pure): STATUSTEXT from a decision's action.

A ground station lists these and QGroundControl speaks them, so each says what the vehicle does
and why in a few words: a hold and the fault or shortfall behind it, a resume with the new plan,
an RTL or LAND and its reason. Other actions say nothing.
"""

from __future__ import annotations

import math

from missions.mavlink.replan import ReplanFault
from missions.mavlink.statustext import OperatorText, Severity, operator_texts
from onboard.policy import Action, ActionKind


def _hold(action: Action) -> tuple[OperatorText, ...]:
    request = action.request
    asked = f"replan {action.request_id} requested"
    if request is None:
        return operator_texts(Severity.WARNING, f"Hold: {action.reason}, {asked}")
    if request.fault_type == ReplanFault.RUL_SHORT:
        short_s = request.fault_magnitude
        what = (f"battery {short_s:.0f} s short" if math.isfinite(short_s) and short_s >= 1.0
                else "battery short")
    else:
        what = f"fault {ReplanFault(request.fault_type).name.lower().replace('_', ' ')}"
    return operator_texts(Severity.WARNING, f"Hold: {what}, {asked}")


def operator_messages(action: Action) -> tuple[OperatorText, ...]:
    """The STATUSTEXT for ``action`` (none for continue and fetch)."""
    reason = action.reason.replace("_", " ")
    if action.kind is ActionKind.HOLD_AND_REQUEST_REPLAN:
        return _hold(action)
    if action.kind is ActionKind.RESUME:
        return operator_texts(Severity.NOTICE, f"Resume: new plan {action.request_id}, "
                                               f"{action.item_count} items")
    if action.kind is ActionKind.RTL:
        return operator_texts(Severity.WARNING, f"RTL: {reason}" if reason else "RTL")
    if action.kind is ActionKind.LAND:
        return operator_texts(Severity.WARNING, f"LAND: {reason}" if reason else "LAND")
    return ()
