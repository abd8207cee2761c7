"""The cached, vectorised path graph builds exactly what the uncached per-pair build does."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from missions.environment import Environment
from missions.graph import (
    STATIC_CACHE_MAX, Paths, UnreachableError, build_paths, clear_static_cache, leg_resources,
    static_cache_len,
)
from missions.performance import PLANNER_ESTIMATE, FlightCondition
from missions.loader import load_scenario
from missions.trajectory import environment_nodes
from tests.missions._reference_graph import (
    free_points, random_environment, reference_build_paths, reference_leg_resources,
    reference_paths, reference_segments,
)

SCENARIOS = ("default", "figure5", "harder")


def _assert_same_paths(new: Paths, ref: Paths) -> None:
    """Same nodes, distances, polylines, flown segments and leg costs (wind included)."""
    assert new.node_ids == ref.node_ids
    np.testing.assert_array_equal(new.positions_enu_m, ref.positions_enu_m)
    np.testing.assert_allclose(new.horizontal_m, ref.horizontal_m, rtol=0.0, atol=1e-9)
    n = len(new.node_ids)
    for i in range(n):
        for j in range(n):
            if i != j:
                a, b = new.path(i, j), ref.path(i, j)
                assert a.shape == b.shape, (new.node_ids[i], new.node_ids[j])
                np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-9)
    for a, b in zip(new.segments(), reference_segments(ref), strict=True):
        assert a.shape == b.shape
        np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-9)
    condition = FlightCondition(wind_east_m_s=2.0, wind_north_m_s=-1.5)
    got = leg_resources(new, PLANNER_ESTIMATE, condition)
    want = reference_leg_resources(ref, PLANNER_ESTIMATE, condition)
    for field in ("distance_m", "time_s", "energy_wh"):
        np.testing.assert_allclose(getattr(got, field), getattr(want, field), rtol=1e-12,
                                   atol=1e-9, err_msg=field)


def _nodes_both_ways(env: Environment, hover: np.ndarray, exclude: frozenset[str]
                     ) -> tuple[Paths, Paths]:
    new = environment_nodes(env, extra={"START": hover}, exclude=exclude).paths
    with reference_paths():
        ref = environment_nodes(env, extra={"START": hover}, exclude=exclude).paths
    return new, ref


@pytest.mark.parametrize("name", SCENARIOS)
def test_scenario_paths_match_the_reference_for_hover_points_and_exclusions(name: str) -> None:
    """On each shipped scenario, several hover points x exclusion sets give the same paths."""
    scenario = load_scenario(name)
    env = scenario.environment
    wps = scenario.waypoint_ids
    hovers = list(free_points(env, 3, seed=1))
    hovers.append(env.waypoint(wps[2]).enu_m)  # hovering exactly over a waypoint
    for hover, cut in zip(hovers, (0, 1, len(wps) // 2, len(wps) - 1), strict=True):
        new, ref = _nodes_both_ways(env, hover, frozenset(wps[:cut]))
        _assert_same_paths(new, ref)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_environment_paths_match_the_reference(seed: int) -> None:
    """On random environments (overlapping buildings included) the paths are the same."""
    env = random_environment(seed)
    ids = env.waypoint_ids()
    for k, hover in enumerate(free_points(env, 3, seed=seed + 10)):
        exclude = frozenset(ids[: 5 * k])
        try:
            ref = reference_build_paths(*_ids_positions(env, hover, exclude))
        except UnreachableError as err:
            with pytest.raises(UnreachableError, match=str(err)):
                build_paths(*_ids_positions(env, hover, exclude))
            continue
        _assert_same_paths(build_paths(*_ids_positions(env, hover, exclude)), ref)


def _ids_positions(env: Environment, hover: np.ndarray, exclude: frozenset[str]
                   ) -> tuple[Environment, tuple[str, ...], np.ndarray]:
    nodes = [env.base, *(w for w in env.waypoints if w.id not in exclude)]
    ids = (*(s.id for s in nodes), "START")
    return env, ids, np.array([*(s.enu_m for s in nodes), hover])


def test_cold_and_warm_builds_are_identical(urban_env: Environment) -> None:
    """The first build (filling the cache) and a cached one return the same arrays."""
    hover = free_points(urban_env, 1, seed=3)[0]
    clear_static_cache()
    cold = environment_nodes(urban_env, extra={"START": hover}).paths
    warm = environment_nodes(urban_env, extra={"START": hover}).paths
    _assert_same_paths(warm, cold)


def test_a_changed_environment_is_not_served_from_the_cache() -> None:
    """Moving one building after a build gives the moved world's paths, not the cached ones."""
    env = random_environment(4)
    hover = free_points(env, 1, seed=5)[0]
    environment_nodes(env, extra={"START": hover})
    moved = dataclasses.replace(env, buildings=(
        dataclasses.replace(env.buildings[0],
                            footprint_enu_m=env.buildings[0].footprint_enu_m + [3.0, -2.0]),
        *env.buildings[1:]))
    args = _ids_positions(moved, hover, frozenset())
    fresh = build_paths(*args)
    _assert_same_paths(fresh, reference_build_paths(*args))
    stale = build_paths(*_ids_positions(env, hover, frozenset()))
    assert not np.allclose(fresh.horizontal_m, stale.horizontal_m)


def test_cache_holds_at_most_its_cap() -> None:
    """Building in more environments than the cap keeps only the cap's worth cached."""
    for seed in range(STATIC_CACHE_MAX + 2):
        env = random_environment(100 + seed, n_buildings=3, n_waypoints=3)
        build_paths(env, ("BASE",), env.base.enu_m[None])
    assert static_cache_len() == STATIC_CACHE_MAX


def test_node_inside_an_obstacle_is_still_refused_when_cached(urban_env: Environment) -> None:
    """A warm cache does not hide a node inside an inflated obstacle."""
    environment_nodes(urban_env)
    b = urban_env.obstacles()[0].footprint_enu_m.mean(axis=0)
    pos = np.array([[urban_env.base.east_m, urban_env.base.north_m, 30.0], [b[0], b[1], 30.0]])
    with pytest.raises(UnreachableError, match="INSIDE"):
        build_paths(urban_env, ("BASE", "INSIDE"), pos)
