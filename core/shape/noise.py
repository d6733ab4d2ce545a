"""The noise level of a sampled curve: robust spread, and the vertices' jitter.

Used by the planner's smoothing spline (its residual budget) and by the self-crossing check
(how large a loop the jitter of a drawing can make).
"""

from __future__ import annotations

import numpy as np

#: Gaussian consistency factor of the median absolute deviation.
_MAD_TO_SIGMA = 1.4826
#: Variance of the fourth difference of unit white noise (binomial coefficients 1 4 6 4 1).
_D4_VARIANCE = 70.0


def robust_sigma(values: np.ndarray) -> float:
    """Standard deviation estimated from the median absolute deviation (ignores outliers)."""
    if values.size == 0:
        return 0.0
    return float(_MAD_TO_SIGMA * np.median(np.abs(values - np.median(values))))


def vertex_noise(points: np.ndarray) -> float:
    """Noise level of uniformly sampled vertices, in their units.

    The fourth difference annihilates cubic trends, so on a smooth curve it is dominated by the
    sample noise; its robust deviation divided by sqrt(70) is that noise's sigma.
    """
    if points.shape[0] < 5:
        return 0.0
    return robust_sigma(np.diff(points, 4, axis=0).ravel()) / np.sqrt(_D4_VARIANCE)
