"""The environment's static graph: each site pair's path edges, summed in flying order."""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix

from missions.loader import load_scenario
from missions.visibility import make_static_graph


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
