"""What the vehicle does when the agent's policy calls for action, under each campaign policy.

- ``none``: no agent at all; the vehicle flies its mission on, as if nothing watched it.
- ``rtl``: the agent watches, and any trigger (an isolated fault, a battery short of the
  mission) sends the vehicle home at once: what the autopilots' failsafes do.
- ``replan``: ours; a trigger holds the vehicle and asks the planner for a new mission.
"""

from __future__ import annotations

from enum import StrEnum

from campaigns.policy_names import CampaignPolicy as CampaignPolicy  # re-exported
from onboard.policy import ActionKind


class Response(StrEnum):
    IGNORE = "ignore"
    RTL = "rtl"
    LAND = "land"
    REPLAN = "replan"


def uses_agent(policy: CampaignPolicy) -> bool:
    return policy is not CampaignPolicy.NONE


def respond(policy: CampaignPolicy, action: ActionKind) -> Response:
    """The vehicle's response to one policy action (FETCH/RESUME are handled by the GCS model)."""
    if policy is CampaignPolicy.NONE or action is ActionKind.CONTINUE:
        return Response.IGNORE
    if action is ActionKind.LAND:
        return Response.LAND
    if action is ActionKind.RTL:
        return Response.RTL
    if action is ActionKind.HOLD_AND_REQUEST_REPLAN:
        return Response.REPLAN if policy is CampaignPolicy.REPLAN else Response.RTL
    return Response.IGNORE
