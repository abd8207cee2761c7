"""Policies: how each answers the agent's actions."""

from __future__ import annotations

import pytest

from campaigns.policies import CampaignPolicy, Response, respond, uses_agent
from onboard.policy import ActionKind


@pytest.mark.parametrize(("policy", "expected"), [
    (CampaignPolicy.NONE, Response.IGNORE), (CampaignPolicy.RTL, Response.RTL),
    (CampaignPolicy.REPLAN, Response.REPLAN)])
def test_a_trigger_is_answered_per_policy(policy: CampaignPolicy, expected: Response) -> None:
    """none flies on, rtl returns at once, replan asks for a plan."""
    assert respond(policy, ActionKind.HOLD_AND_REQUEST_REPLAN) is expected


def test_only_none_flies_without_the_agent() -> None:
    """The none policy has no agent to consult."""
    assert not uses_agent(CampaignPolicy.NONE)
    assert uses_agent(CampaignPolicy.RTL) and uses_agent(CampaignPolicy.REPLAN)
