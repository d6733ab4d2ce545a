"""Curvature and radius of curvature (ROC) of a sampled planar curve, and the paper's smoothing.

The paper (Sec. "Fixture Planning") takes the ROC r_i of every vertex, fits a spline and smooths
it by a moving average of window w. Two choices make that robust here:

* The smoothing is fitted to the vertices, not to the r_i: curvature is a second derivative,
  so a 0.3 mm jitter of a hand-drawn stroke sampled every 5 mm makes the raw r_i noisier than
  the bends they should reveal, while the vertices themselves are clean to three orders of
  magnitude. The vertices are smoothed within the standard residual budget s = n sigma^2
  (sigma, the vertices' noise, estimated robustly from fourth differences) by the discrete
  quintic smoothing spline of :mod:`core.planning.smoothing`, whose curvature is read at every
  vertex. (The "spline" fields keep the paper's word for this fit.)
* The moving average runs on the signed curvature kappa = 1/r, not on r: r diverges on straight
  stretches, where kappa is simply ~0. The bend apexes (the paper's local extrema of r(v)) are
  then the extrema of signed curvature, and ROC is reported as 1/kappa, capped.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from core import validate
from core.planning.smoothing import smooth_samples
from core.shape.noise import robust_sigma, vertex_noise

__all__ = ["robust_sigma", "vertex_noise"]  # re-exported: the planner's noise estimates

#: |ROC| reported for (nearly) straight samples, in [m]; JSON has no infinity.
ROC_CAP_M = 100.0

#: Vertex noise below this fraction of the curve's extent is round-off, not noise.
_EXACT_RELATIVE_NOISE = 1e-6


class CurvatureResult(NamedTuple):
    """Curvature along a curve, raw and smoothed.

    Attributes:
        kappa_raw: Signed curvature of each vertex (circumradius of vertex triples), in [1/m].
        kappa_spline: Curvature of the smoothed vertices (the paper's spline), in [1/m].
        kappa_smoothed: After the moving-average passes, in [1/m].
        vertex_sigma: Robust noise level of the vertices, in [m].
        spline_points: The smoothed vertices, at the vertices' arc lengths: the shape with the
            drawing's noise removed, in [m].  # (N, 2)
    """

    kappa_raw: np.ndarray
    kappa_spline: np.ndarray
    kappa_smoothed: np.ndarray
    vertex_sigma: float
    spline_points: np.ndarray


def menger_curvature(points: np.ndarray) -> np.ndarray:
    """Signed curvature from the circumcircle of each vertex triple, in [1/m].

    kappa_i = 4 * area(p_{i-1}, p_i, p_{i+1}) / (|a| |b| |c|), positive for left turns
    (counter-clockwise). The two end vertices copy their neighbours.

    Args:
        points: Polyline vertices in [m].  # (N, 2), N >= 3

    Returns:
        Signed curvature per vertex.  # (N,)
    """
    p = np.asarray(points, dtype=float)
    a = p[1:-1] - p[:-2]
    b = p[2:] - p[1:-1]
    c = p[2:] - p[:-2]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    denom = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1) * np.linalg.norm(c, axis=1)
    inner = np.divide(2.0 * cross, denom, out=np.zeros_like(cross), where=denom > 0.0)
    return np.concatenate([inner[:1], inner, inner[-1:]])


def derivative_curvature(d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Signed curvature (x' y'' - y' x'') / |p'|^3 from first and second derivatives.

    Args:
        d1: First derivative of the curve along its parameter.  # (N, 2)
        d2: Second derivative.  # (N, 2)

    Returns:
        Signed curvature per sample, in [1/m] for a curve in [m].  # (N,)
    """
    num = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    speed3 = np.linalg.norm(d1, axis=1) ** 3
    return np.divide(num, speed3, out=np.zeros_like(num), where=speed3 > 0.0)


def spline_curvature(points: np.ndarray, step: float) -> tuple[np.ndarray, float, np.ndarray]:
    """Curvature of the smoothed vertices (:mod:`core.planning.smoothing`) at every vertex.

    Args:
        points: Vertices at uniform arc-length spacing ``step``, in [m].  # (N, 2), N >= 4
        step: The spacing, in [m].

    Returns:
        The smoothed curve's signed curvature at every vertex (N,), the vertex noise sigma in
        [m] and the smoothed points (N, 2).
    """
    sigma = vertex_noise(points)
    extent = float(np.ptp(points, axis=0).max())
    # Below this the vertices are exact (a clean polyline): keep them instead of smoothing
    # away round-off.
    exact = sigma <= _EXACT_RELATIVE_NOISE * extent
    smoothed = smooth_samples(points, step, 0.0 if exact else points.size * sigma**2)
    return derivative_curvature(smoothed.d1, smoothed.d2), sigma, smoothed.values


def moving_average(values: np.ndarray, window: int, passes: int) -> np.ndarray:
    """``passes`` centred moving averages of ``window`` samples (ends held at their values)."""
    validate.at_least("window", window, 1)
    validate.at_least("passes", passes, 0)
    out = np.asarray(values, dtype=float)
    for _ in range(passes if window > 1 else 0):
        out = _box_filter(out, window)
    return out


def _box_filter(values: np.ndarray, window: int) -> np.ndarray:
    """Mean over ``window`` samples, the ends held (scipy.ndimage.uniform_filter1d, "nearest").

    The window of sample i is ``[i - window // 2, i - window // 2 + window)``; numpy's
    cumulative sum does it without importing scipy.ndimage.
    """
    left = window // 2
    padded = np.pad(values, (left, window - 1 - left), mode="edge")
    total = np.concatenate([[0.0], np.cumsum(padded)])
    return (total[window:] - total[:-window]) / window


def curvature_profile(points: np.ndarray, step: float, window: int, passes: int) -> CurvatureResult:
    """Raw, spline and smoothed signed curvature of a uniformly resampled curve.

    Args:
        points: Vertices at uniform arc-length spacing ``step``, in [m].  # (N, 2)
        step: Sample spacing in [m].
        window: Moving-average window in samples (>= 1).
        passes: Number of moving-average passes (>= 0).
    """
    kappa_raw = menger_curvature(points)
    if points.shape[0] >= 4:
        kappa_spline, sigma, smooth = spline_curvature(points, step)
    else:
        kappa_spline, sigma, smooth = kappa_raw, 0.0, np.asarray(points, dtype=float)
    return CurvatureResult(kappa_raw, kappa_spline, moving_average(kappa_spline, window, passes),
                           sigma, smooth)


def roc_from_curvature(kappa: np.ndarray, cap: float = ROC_CAP_M) -> np.ndarray:
    """Signed radius of curvature 1/kappa, clipped to [-cap, cap] where the curve is straight."""
    kappa = np.asarray(kappa, dtype=float)
    floor = 1.0 / cap
    safe = np.where(np.abs(kappa) > floor, kappa, np.where(kappa < 0.0, -floor, floor))
    return 1.0 / safe
