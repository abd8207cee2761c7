"""Dijkstra's shortest paths over the visibility graphs (pure: numpy, scipy only for big graphs).

``shortest_paths`` returns what ``scipy.sparse.csgraph.shortest_path(method="D")`` does for the
same graph: each source's distances and each vertex's predecessor (``NO_VERTEX`` at the source
and where unreachable). A graph of a city block is searched here, all sources at once on a dense
weight matrix, so planning one request does not import scipy (a few hundred milliseconds of a
fresh process); a big graph goes to scipy, whose sparse search is faster there. Both scan the
nearest open vertex next and keep the first path found of equally short ones (which of two
equally near vertices is scanned first may differ); the shipped environments' graphs give the
same distances and predecessors both ways (tests/missions/test_shortest_paths.py).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

NO_VERTEX = -9999  # scipy's predecessor mark for the source itself and unreachable vertices
# Above this many vertex visits (vertices^2 x sources) the dense search costs more than importing
# and running scipy's.
DENSE_MAX_WORK = 2_000_000


def shortest_paths(k: int, rows: NDArray[np.int64], cols: NDArray[np.int64],
                   weights: NDArray[np.float64], sources: NDArray[np.int64]
                   ) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """Distances (sources, k) and predecessors (sources, k, int32) over the directed edges
    ``rows[e] -> cols[e]`` of positive length ``weights[e]`` (each pair at most once)."""
    sources = np.asarray(sources, dtype=np.int64)
    if k * k * len(sources) > DENSE_MAX_WORK:
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import shortest_path

        graph = csr_matrix((weights, (rows, cols)), shape=(k, k))
        dist, pred = shortest_path(graph, method="D", directed=True, return_predecessors=True,
                                   indices=sources)
        return dist, pred.astype(np.int32)
    return _dense(k, rows, cols, weights, sources)


def _dense(k: int, rows: NDArray[np.int64], cols: NDArray[np.int64],
           weights: NDArray[np.float64], sources: NDArray[np.int64]
           ) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    m = len(sources)
    w = np.full((k, k), np.inf)
    w[rows, cols] = weights
    at = np.arange(m)
    dist = np.full((m, k), np.inf)
    dist[at, sources] = 0.0
    pred = np.full((m, k), NO_VERTEX, dtype=np.int32)
    done = np.zeros((m, k), dtype=bool)
    for _ in range(k):
        open_dist = np.where(done, np.inf, dist)
        u = np.argmin(open_dist, axis=1)
        du = open_dist[at, u]
        live = np.isfinite(du)
        if not live.any():
            break
        done[at[live], u[live]] = True
        through = du[:, None] + w[u]
        better = (through < dist) & ~done & live[:, None]
        dist = np.where(better, through, dist)
        pred = np.where(better, u[:, None].astype(np.int32), pred)
    return dist, pred
