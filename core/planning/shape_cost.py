"""The shape cost J_s (paper eq. 3) under the taut-segment assumption.

Between consecutive supports the taut cable is the straight chord joining them, so a span's cost
is the integral over the desired segment of its distance to that chord, in [m^2]; J_s is the sum
over spans. The shape's two ends count as supports.
"""

from __future__ import annotations

import numpy as np


def chord_deviation(points: np.ndarray, start: int, stop: int) -> np.ndarray:
    """Distance of samples ``start..stop`` (inclusive) to the chord between those two samples.

    Args:
        points: Desired shape samples in [m].  # (N, 2)
        start: Index of the span's first support.
        stop: Index of the span's second support (> start).

    Returns:
        Point-to-segment distance of every sample of the span, in [m].  # (stop - start + 1,)
    """
    seg = points[start : stop + 1]
    a, b = points[start], points[stop]
    ab = b - a
    length2 = float(ab @ ab)
    if length2 == 0.0:
        return np.linalg.norm(seg - a, axis=1)
    t = np.clip((seg - a) @ ab / length2, 0.0, 1.0)
    return np.linalg.norm(seg - (a + t[:, None] * ab), axis=1)


def span_cost(points: np.ndarray, start: int, stop: int, step: float) -> float:
    """Integral over the span of the deviation from its chord (trapezoid rule), in [m^2]."""
    return float(np.trapezoid(chord_deviation(points, start, stop), dx=step))


def shape_cost(points: np.ndarray, supports: np.ndarray, step: float) -> float:
    """J_s for sorted support indices that include both end samples, in [m^2]."""
    return float(
        sum(span_cost(points, int(i), int(j), step) for i, j in zip(supports[:-1], supports[1:],
                                                                      strict=True))
    )
