"""The campaigns' in-process GCS: its margin."""

from __future__ import annotations


from campaigns.draws import base_scenario
from campaigns.planner import PlannerSettings


def test_margin_is_floored_at_the_agents_unless_the_risk_study_lifts_it() -> None:
    """The GCS margin is never below the agent's 5 %; the risk study may go lower."""
    sc = base_scenario()
    assert PlannerSettings(gcs_margin_frac=0.0).margin_frac(sc) == sc.replanning.agent_margin_frac
    assert PlannerSettings(gcs_margin_frac=0.0, floor_at_agent_margin=False).margin_frac(sc) == 0.0
    assert PlannerSettings(gcs_margin_frac=0.12).margin_frac(sc) == 0.12
