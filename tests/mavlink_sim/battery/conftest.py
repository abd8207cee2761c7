"""Packs shared by the battery tests (states are immutable, so sharing is safe)."""

from __future__ import annotations

import numpy as np
import pytest

from mavlink_sim.battery import PackSpec, PackState, new_pack, step


def discharge(state: PackState, *, power_w: float, seconds: float, dt_s: float = 0.1) -> PackState:
    """``state`` after ``seconds`` at constant ``power_w``."""
    for _ in range(round(seconds / dt_s)):
        state = step(state, power_w=power_w, dt_s=dt_s)
    return state


@pytest.fixture(scope="session")
def aged_pack() -> PackState:
    """A 4S3P pack after 80 flights: the widest spread the project flies."""
    return new_pack(PackSpec(), past_flights=80, rng=np.random.default_rng(2024))


@pytest.fixture(scope="session")
def flown_pack(aged_pack: PackState) -> PackState:
    """``aged_pack`` after ten minutes at 180 W."""
    return discharge(aged_pack, power_w=180.0, seconds=600.0, dt_s=0.5)
