"""Smoothing of uniformly spaced curve samples within a residual budget (Whittaker-Henderson).

The smoothed samples f minimise |D3 f|^2 among all f with sum_i |y_i - f_i|^2 = S, where D3
takes third differences along the samples. This is the discrete form of the quintic smoothing
spline (Whittaker 1923; the same residual budget S = n sigma^2 as FITPACK's smoothing
splines). Penalising the third difference, rather than the second, leaves every sampled
parabola, and so every circular arc to second order, unpenalised: a bend's curvature is kept up
to the curve's ends, where a cubic smoothing spline's natural end conditions would pull it to
zero over the smoothing length.

With the Lagrange multiplier lam the minimiser solves the symmetric positive definite,
seven-banded system (I + lam D3^T D3) f = y; the residual grows with lam, so the lam that
spends S exactly is found by bisection on log(lam). S = 0 gives f = y. Derivatives at the
samples are second-order finite differences of f (one-sided at the ends).

numpy and ``scipy.linalg`` suffice: ``scipy.interpolate`` costs about 0.9 s to import, more than
planning a small shape.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.linalg import solveh_banded

from core.errors import InputError

#: Third-difference stencil.
_D3 = np.array([-1.0, 3.0, -3.0, 1.0])
#: Search range of lam (dimensionless): smoothing lengths (~lam^(1/6)) from under one to about
#: 150 samples. Above ~1e13 the identity drowns in lam D3^T D3's round-off (its null space, the
#: parabolas, makes it singular), so stiffer fits are the least-squares parabola itself.
_LOG_LAM_RANGE = (np.log(1e-8), np.log(1e13))
#: Bisection stops when the residual is within this fraction of the budget (the budget itself
#: is an estimate of the noise, good to a few per cent).
_BUDGET_RTOL = 1e-3
_MAX_STEPS = 100


class SmoothedSamples(NamedTuple):
    """Smoothed samples and their derivatives along the sample parameter.

    Attributes:
        values: f_i.  # (N, D)
        d1: df/ds at each sample.  # (N, D)
        d2: d2f/ds2 at each sample.  # (N, D)
    """

    values: np.ndarray
    d1: np.ndarray
    d2: np.ndarray


def smooth_samples(points: np.ndarray, step: float, budget: float) -> SmoothedSamples:
    """The smoothest samples (in third differences) within ``budget`` of ``points``.

    Args:
        points: Samples at the uniform parameter spacing ``step``.  # (N, D), N >= 4
        step: The spacing h, > 0 (arc length in [m] for the planner's curves).
        budget: S, the sum over samples and coordinates of squared residuals to spend, >= 0
            (in [m^2]); 0 keeps the samples as they are.

    Returns:
        Values and first and second derivatives at the samples.
    """
    y = np.asarray(points, dtype=float)
    if y.ndim != 2 or y.shape[0] < 4:
        raise InputError(f"smoothing needs (N >= 4, D) samples, got shape {y.shape}")
    if not step > 0.0 or not budget >= 0.0:
        raise InputError(f"step must be > 0 and budget >= 0, got {step!r} and {budget!r}")
    values = y if budget == 0.0 else _spend_budget(y, float(budget))
    return SmoothedSamples(values, *_derivatives(values, float(step)))


def _penalty_bands(n: int) -> np.ndarray:
    """D3^T D3, (4, n), in the upper banded form of :func:`scipy.linalg.solveh_banded`."""
    rows = n - 3
    bands = np.zeros((4, n))
    for k in range(4):  # k-th superdiagonal, stored right-aligned in row 3 - k
        for a in range(4 - k):
            bands[3 - k, a + k : a + k + rows] += _D3[a] * _D3[a + k]
    return bands


def _smooth(y: np.ndarray, penalty: np.ndarray, lam: float) -> np.ndarray:
    ab = lam * penalty
    ab[3] += 1.0
    return solveh_banded(ab, y, check_finite=False)


def _spend_budget(y: np.ndarray, budget: float) -> np.ndarray:
    """Bisection on log(lam) for the f whose residual is ``budget``.

    If even the least-squares parabola is within the budget, it is the answer (lam -> inf);
    if the stiffest solvable lam is still within it, that fit is kept (a little less smoothing
    than the budget allows).
    """
    parabola = _parabola_fit(y)
    if np.sum((y - parabola) ** 2) <= budget:
        return parabola
    penalty = _penalty_bands(y.shape[0])
    lo, hi = _LOG_LAM_RANGE
    f = _smooth(y, penalty, float(np.exp(hi)))
    if np.sum((y - f) ** 2) <= budget:
        return f
    for _ in range(_MAX_STEPS):
        mid = 0.5 * (lo + hi)
        f = _smooth(y, penalty, float(np.exp(mid)))
        residual = float(np.sum((y - f) ** 2))
        if abs(residual - budget) <= _BUDGET_RTOL * budget:
            break
        lo, hi = (lo, mid) if residual > budget else (mid, hi)
    return f


def _parabola_fit(y: np.ndarray) -> np.ndarray:
    """Least-squares parabola through the samples, per coordinate: D3's null space."""
    t = np.linspace(-1.0, 1.0, y.shape[0])
    basis = np.column_stack([np.ones_like(t), t, t**2])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return basis @ coef


def _derivatives(f: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Second-order first and second differences (one-sided second order at the ends)."""
    d1 = np.gradient(f, h, axis=0, edge_order=2)
    d2 = np.empty_like(f)
    d2[1:-1] = (f[2:] - 2.0 * f[1:-1] + f[:-2]) / h**2
    d2[0] = (2.0 * f[0] - 5.0 * f[1] + 4.0 * f[2] - f[3]) / h**2
    d2[-1] = (2.0 * f[-1] - 5.0 * f[-2] + 4.0 * f[-3] - f[-4]) / h**2
    return d1, d2
