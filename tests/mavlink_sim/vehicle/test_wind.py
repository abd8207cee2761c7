"""Wind: the scenario's steady wind plus seeded small gusts."""

from __future__ import annotations

import numpy as np
import pytest

from mavlink_sim.vehicle.wind import Gust, WindModel, step_gust, wind_at


def test_no_gusts_means_the_steady_wind() -> None:
    """With sigma 0 the wind is exactly the mean."""
    model = WindModel(mean_east_m_s=2.0, mean_north_m_s=-1.0, gust_sigma_m_s=0.0)
    gust = step_gust(Gust(), model, dt_s=0.1, rng=np.random.default_rng(0))
    assert wind_at(model, gust) == (2.0, -1.0)


def test_gusts_are_small_and_stationary() -> None:
    """Over a long run the gust's standard deviation is the configured sigma."""
    model = WindModel(mean_east_m_s=0.0, mean_north_m_s=0.0, gust_sigma_m_s=0.3)
    rng = np.random.default_rng(1)
    gust, samples = Gust(), []
    for _ in range(20000):
        gust = step_gust(gust, model, dt_s=1.0, rng=rng)
        samples.append(gust.east_m_s)
    assert np.std(samples) == pytest.approx(0.3, rel=0.15)


def test_gusts_repeat_with_the_seed() -> None:
    """The same seed gives the same gusts."""
    model = WindModel(mean_east_m_s=0.0, mean_north_m_s=0.0)
    a = step_gust(Gust(), model, dt_s=1.0, rng=np.random.default_rng(5))
    b = step_gust(Gust(), model, dt_s=1.0, rng=np.random.default_rng(5))
    assert a == b


def test_wind_model_rejects_negative_sigma() -> None:
    """A negative gust strength is an error."""
    with pytest.raises(ValueError, match="gust_sigma"):
        WindModel(mean_east_m_s=0.0, mean_north_m_s=0.0, gust_sigma_m_s=-1.0)
