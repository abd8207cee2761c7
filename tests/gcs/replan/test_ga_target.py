from __future__ import annotations

import pytest

from gcs.replan.ga.evaluate import make_space
from gcs.replan.ga.target import target_fitness
from tests.gcs.replan.conftest import make_problem

# Start (0,0), goal (10,0). Detours start->w->goal: A (5,0) 10 m, reward 5 -> 0.5 per m;
# B (5,5) 2*sqrt(50) = 14.14 m, reward 1 -> 0.071; C (5,20) 2*sqrt(425) = 41.23 m, reward 5
# -> 0.121. Algorithm 2 takes them in the order A, C, B.
_POINTS = [(0, 0), (10, 0), (5, 0), (5, 5), (5, 20)]
_REWARDS = [0, 0, 5, 1, 5]


def test_target_sums_rewards_while_detours_fit() -> None:
    """Limit 55 m: A (10) and C (10 + 41.23 = 51.23) fit, B would reach 65.37: target 5 + 5."""
    p = make_problem(_POINTS, _REWARDS, limit=55.0)
    assert target_fitness(make_space(p)) == pytest.approx(10.0)


def test_target_stops_at_first_overrun() -> None:
    """Limit 30 m: A fits, C overruns and ends the loop, so B (24.14 m) is never added: target 5."""
    p = make_problem(_POINTS, _REWARDS, limit=30.0)
    assert target_fitness(make_space(p)) == pytest.approx(5.0)


def test_target_skips_originals_beyond_the_cap() -> None:
    """With A and C originals and at most one kept, C is skipped and B (24.14 + 10) still fits."""
    p = make_problem(_POINTS, _REWARDS, limit=55.0, originals=(2, 4), max_originals=1)
    assert target_fitness(make_space(p)) == pytest.approx(6.0)
