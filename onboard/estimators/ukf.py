"""A batched unscented Kalman filter: one small filter per series group, stepped together.

Every group has the same state layout and its own mean and covariance; stacking them keeps the
per-sample cost at a few dozen numpy calls however many groups the pack has. The transition and
measurement functions take sigma points shaped (groups, points, states) and return the same
leading shape, so the battery model stays vectorised.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class SigmaWeights:
    """Merwe's scaled weights for ``n`` states."""

    n: int
    mean: Array
    cov: Array
    scale: float

    @staticmethod
    def merwe(n: int, *, alpha: float = 0.5, beta: float = 2.0, kappa: float = 0.0) -> SigmaWeights:
        lam = alpha**2 * (n + kappa) - n
        wm = np.full(2 * n + 1, 1.0 / (2.0 * (n + lam)))
        wc = wm.copy()
        wm[0] = lam / (n + lam)
        wc[0] = wm[0] + (1.0 - alpha**2 + beta)
        return SigmaWeights(n=n, mean=wm, cov=wc, scale=float(np.sqrt(n + lam)))


def sigma_points(mean: Array, cov: Array, weights: SigmaWeights) -> Array:
    """(groups, 2n+1, n) points around each group's mean."""
    sym = 0.5 * (cov + cov.transpose(0, 2, 1))
    root = np.linalg.cholesky(sym + _jitter(weights.n)) * weights.scale
    offsets = root.transpose(0, 2, 1)  # rows of L^T are the columns of L
    centre = mean[:, None, :]
    return np.concatenate([centre, centre + offsets, centre - offsets], axis=1)


@cache
def _jitter(n: int) -> Array:
    """What keeps a covariance that rounding left barely positive definite factorable."""
    out = 1e-12 * np.eye(n)
    out.flags.writeable = False
    return out


def ukf_step(
    mean: Array,
    cov: Array,
    *,
    weights: SigmaWeights,
    transition: Callable[[Array], Array],
    measure: Callable[[Array], Array],
    process_cov: Array,
    measurement_var: Array,
    measurement: Array,
    update_mask: NDArray[np.bool_],
) -> tuple[Array, Array, Array, Array]:
    """Predict and update every group with its scalar measurement.

    Returns (mean, cov, innovation, innovation variance); groups outside ``update_mask`` are
    only predicted, so a group that has left the circuit cannot corrupt the others.
    """
    points = transition(sigma_points(mean, cov, weights))
    prior = np.einsum("p,gpn->gn", weights.mean, points)
    dev = points - prior[:, None, :]
    prior_cov = np.einsum("p,gpn,gpm->gnm", weights.cov, dev, dev) + process_cov
    predicted = measure(points)  # (groups, points)
    z_mean = predicted @ weights.mean
    z_dev = predicted - z_mean[:, None]
    s = (z_dev**2) @ weights.cov + measurement_var
    cross = np.einsum("p,gpn,gp->gn", weights.cov, dev, z_dev)
    gain = cross / s[:, None]
    innovation = measurement - z_mean
    use = update_mask.astype(np.float64)
    post = prior + (use * innovation)[:, None] * gain
    post_cov = prior_cov - use[:, None, None] * np.einsum("gn,gm->gnm", gain, gain) * s[
        :, None, None
    ]
    return post, post_cov, innovation, s
