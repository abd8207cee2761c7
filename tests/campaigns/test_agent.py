"""The in-process agent's view of the simulated vehicle's mission."""

from __future__ import annotations

from campaigns.agent import item_plans
from campaigns.cosim import CosimSettings, _Flight
from campaigns.draws import draw
from campaigns.policies import CampaignPolicy
from mavlink_sim.vehicle.nav_items import Step


def test_the_landing_item_is_marked_as_a_landing() -> None:
    """Exactly the NAV_LAND items are costed as transit at altitude then descent."""
    vehicle = _Flight(draw(0), CampaignPolicy("replan"), CosimSettings()).vehicle
    plans = item_plans(vehicle)
    lands = [item.step is Step.LAND for item in vehicle.items]
    assert any(lands)
    assert [p.lands for p in plans] == lands
