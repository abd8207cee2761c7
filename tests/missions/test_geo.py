"""ENU <-> WGS84 conversions."""

from __future__ import annotations

import numpy as np
import pytest

from missions.geo import GeodeticOrigin, enu_to_geodetic, geodetic_to_enu

ORIGINS = [
    GeodeticOrigin(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0),
    GeodeticOrigin(lat_deg=-35.363261, lon_deg=149.165230, alt_amsl_m=584.0),
    GeodeticOrigin(lat_deg=78.2, lon_deg=-15.6, alt_amsl_m=0.0),
]


@pytest.mark.parametrize("origin", ORIGINS)
def test_round_trip_within_a_millimetre(origin: GeodeticOrigin) -> None:
    """ENU -> WGS84 -> ENU returns every point within 1 mm, kilometres from the origin."""
    rng = np.random.default_rng(1)
    enu = rng.uniform([-3000, -3000, -50], [3000, 3000, 500], size=(500, 3))
    back = geodetic_to_enu(origin, enu_to_geodetic(origin, enu))
    assert np.abs(back - enu).max() < 1e-3


def test_east_is_east_and_up_is_up() -> None:
    """100 m east raises longitude at constant latitude; 10 m up raises altitude by 10 m."""
    o = ORIGINS[0]
    east = enu_to_geodetic(o, [100.0, 0.0, 0.0])
    up = enu_to_geodetic(o, [0.0, 0.0, 10.0])
    assert east[1] > o.lon_deg and abs(east[0] - o.lat_deg) < 1e-5
    assert up[2] == pytest.approx(o.alt_amsl_m + 10.0, abs=1e-6)


def test_origin_rejects_out_of_range_latitude() -> None:
    """A latitude beyond the poles is refused with the value named."""
    with pytest.raises(ValueError, match="lat_deg"):
        GeodeticOrigin(lat_deg=95.0, lon_deg=0.0, alt_amsl_m=0.0)
