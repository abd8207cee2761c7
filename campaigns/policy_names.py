"""The campaign policies' names (a light module: `gcs campaign --help` lists them without
importing the agent's policy, numpy or the simulator). What each one does: campaigns.policies."""

from __future__ import annotations

from enum import StrEnum


class CampaignPolicy(StrEnum):
    NONE = "none"
    RTL = "rtl"
    REPLAN = "replan"
