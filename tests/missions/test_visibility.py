"""missions.visibility: the all-pairs blocked table against the plain tests, and each site pair's
path edges summed in flying order."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_matrix

from missions.environment import Environment
from missions.loader import load_scenario
from missions.visibility import blocked_pairs, blocked_segments, make_static_graph
from tests.missions._reference_graph import random_environment


def _vertices(env: Environment) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    graph = make_static_graph(env)
    return graph.vertices, graph.obstacles


def _plain(points: np.ndarray, polygons: tuple[np.ndarray, ...]) -> np.ndarray:
    pp, qq = np.triu_indices(len(points), 1)
    return blocked_segments(points[pp], points[qq], polygons)


@pytest.mark.parametrize("seed", range(6))
def test_blocked_pairs_match_the_per_segment_test_on_random_environments(seed: int) -> None:
    """Overlapping buildings, sites near them, corners: the same table, pair for pair."""
    points, polygons = _vertices(random_environment(seed, n_buildings=20, n_waypoints=40))
    np.testing.assert_array_equal(blocked_pairs(points, polygons), _plain(points, polygons))


def test_blocked_pairs_match_on_the_district() -> None:
    """385 vertices among the district's buildings: the same 73,920 answers."""
    points, polygons = _vertices(load_scenario("district").environment)
    got = blocked_pairs(points, polygons)
    assert got.any() and not got.all()
    np.testing.assert_array_equal(got, _plain(points, polygons))


def test_points_inside_a_circle_on_its_edge_repeated_and_in_line() -> None:
    """Points inside a polygon's circumscribed circle (every direction is a candidate), on a
    polygon's edge line, a repeated point (a zero-length segment, never blocked) and a row of
    points in line through a building: the same answers as segment by segment."""
    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    far = square + [40.0, 0.0]
    points = np.array([[5.0, -1.0], [5.0, -1.0], [-3.0, 5.0], [13.0, 5.0], [23.0, 5.0],
                       [53.0, 5.0], [0.0, -5.0], [0.0, 15.0], [10.0, 12.0], [-1.0, 11.0],
                       [45.0, 12.0], [45.0, -2.0]])
    got = blocked_pairs(points, (square, far))
    np.testing.assert_array_equal(got, _plain(points, (square, far)))
    pp, qq = np.triu_indices(len(points), 1)
    assert not got[(pp == 0) & (qq == 1)].any()  # the repeated point
    assert got[(pp == 2) & (qq == 3)].all()  # straight through the first square
    assert not got[(pp == 6) & (qq == 7)].any()  # along its left edge


def test_no_points_and_one_point_give_empty_tables() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert blocked_pairs(np.zeros((0, 2)), (square,)).shape == (0,)
    assert blocked_pairs(np.array([[5.0, 5.0]]), (square,)).shape == (0,)


def test_path_sums_are_the_sparse_products_bit_for_bit() -> None:
    """PathEdges.sums adds each row's columns in order from zero, as a sparse matrix of ones
    times the costs does."""
    g = make_static_graph(load_scenario("harder").environment)
    paths = g.site_paths
    costs = np.random.default_rng(3).uniform(0.1, 50.0, (paths.n_columns, 3))
    matrix = csr_matrix((np.ones(len(paths.columns)), paths.columns, paths.indptr),
                        shape=(len(paths.indptr) - 1, paths.n_columns))
    got = paths.sums(costs)
    assert got.shape == (g.n_sites * g.n_sites, 3)
    assert np.array_equal(got, matrix @ costs)
    assert (np.diff(paths.indptr) > 1).any()  # some paths bend round a building
