"""The dense Dijkstra against scipy's, on the shipped environments and on random graphs."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

import missions.shortest_paths
from missions.loader import load_scenario
from missions.shortest_paths import NO_VERTEX, shortest_paths
from missions.visibility import make_static_graph


def _scipy(k: int, rows: np.ndarray, cols: np.ndarray, weights: np.ndarray,
           sources: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    graph = csr_matrix((weights, (rows, cols)), shape=(k, k))
    dist, pred = shortest_path(graph, method="D", directed=True, return_predecessors=True,
                               indices=sources)
    return dist, pred.astype(np.int32)


@pytest.mark.parametrize("name", ["default", "harder", "figure5"])
def test_a_shipped_environment_gets_scipys_paths(name: str) -> None:
    """Every site's distances and predecessors over the environment's graph, bit for bit."""
    g = make_static_graph(load_scenario(name).environment)
    k, sources = len(g.vertices), np.arange(g.n_sites)
    assert k * k * len(sources) <= missions.shortest_paths.DENSE_MAX_WORK  # the dense search
    dist, pred = shortest_paths(k, g.edge_rows, g.edge_cols, g.edge_m, sources)
    want_dist, want_pred = _scipy(k, g.edge_rows, g.edge_cols, g.edge_m, sources)
    assert np.array_equal(dist, want_dist) and np.array_equal(pred, want_pred)


def test_random_graphs_with_unreachable_parts_get_scipys_paths() -> None:
    """Random points joined by random edges of their lengths; some vertices cut off."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        k = int(rng.integers(2, 60))
        xy = rng.uniform(0, 500, (k, 2))
        pp, qq = np.triu_indices(k, 1)
        keep = rng.random(len(pp)) < 0.15
        pp, qq = pp[keep], qq[keep]
        w = np.linalg.norm(xy[pp] - xy[qq], axis=1)
        rows, cols, weights = np.concatenate([pp, qq]), np.concatenate([qq, pp]), np.tile(w, 2)
        sources = rng.choice(k, size=min(k, 5), replace=False)
        dist, pred = shortest_paths(k, rows, cols, weights, sources)
        want_dist, want_pred = _scipy(k, rows, cols, weights, sources)
        assert np.array_equal(dist, want_dist) and np.array_equal(pred, want_pred)
        assert (pred[np.arange(len(sources)), sources] == NO_VERTEX).all()


def test_a_big_graph_goes_to_scipy(monkeypatch: pytest.MonkeyPatch) -> None:
    """Above the dense search's limit the answer is scipy's own."""
    g = make_static_graph(load_scenario("default").environment)
    k, sources = len(g.vertices), np.arange(3)
    monkeypatch.setattr(missions.shortest_paths, "_dense", None)  # would fail if called
    monkeypatch.setattr(missions.shortest_paths, "DENSE_MAX_WORK", 0)
    dist, pred = shortest_paths(k, g.edge_rows, g.edge_cols, g.edge_m, sources)
    want_dist, want_pred = _scipy(k, g.edge_rows, g.edge_cols, g.edge_m, sources)
    assert np.array_equal(dist, want_dist) and np.array_equal(pred, want_pred)
