"""The population's similarity: the paper's delta, where high values mean poor diversity."""

from __future__ import annotations

import numpy as np

from gcs.replan.ga.evaluate import Masks


def similarity(masks: Masks) -> float:
    """Share of the population that duplicates another member: 0 all distinct, -> 1 all equal.

    The paper never defines delta, only that high values are poor (line 11 restarts above .75).
    Duplicates are what elitism and rejected offspring (copies of a parent) produce as the search
    converges; the share is exact and costs one sort.
    """
    p = len(masks)
    if p <= 1:
        return 0.0
    packed = np.packbits(masks, axis=1)
    if packed.shape[1] <= 8:
        words = np.zeros((p, 8), dtype=np.uint8)
        words[:, : packed.shape[1]] = packed
        # return_index: numpy's plain unique would load numpy.ma (a tenth of a second of a fresh
        # process) to check for a masked array.
        unique = len(np.unique(words.view(np.uint64).ravel(), return_index=True)[0])
    else:
        unique = len(np.unique(packed, axis=0, return_index=True)[0])
    return (p - unique) / (p - 1)
