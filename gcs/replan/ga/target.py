"""Algorithm 2: the target fitness the population's mean fitness should reach."""

from __future__ import annotations

import numpy as np

from gcs.replan.ga.evaluate import Space


def target_fitness(space: Space) -> float:
    """Take waypoints by reward per distance of start -> w -> goal while the summed detours fit.

    Line 2 sorts by "values"; the text says reward-to-distance using the distances from start and
    goal, which is what is used here (the distance resource). Originals beyond ``max_originals``
    are skipped, since no feasible plan can count them; any other overrun ends the loop (line 12).
    """
    m = space.m
    detour = space.arcs[0, :m] + space.arcs[1:, m]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(detour[:, 0] > 0, space.rewards / detour[:, 0], np.inf)
    ratio = np.where(space.rewards > 0, ratio, 0.0)
    f = 0.0
    r = np.zeros(3)
    kept = 0
    for j in np.argsort(-ratio, kind="stable"):
        if space.is_original[j] and kept >= space.max_originals:
            continue
        if np.all(r + detour[j] <= space.limits):
            f += float(space.rewards[j])
            r = r + detour[j]
            kept += int(space.is_original[j])
        else:
            break
    return f
