"""Known answers for the curvature and ROC smoothing."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.planning.curvature import (
    ROC_CAP_M,
    curvature_profile,
    derivative_curvature,
    menger_curvature,
    moving_average,
    roc_from_curvature,
    vertex_noise,
)
from core.shape.curve import resample


def arc(radius, sweep, step=0.005, noise=0.0, seed=0):
    """Exact samples of a circular arc at uniform arc-length spacing."""
    th = np.arange(0.0, sweep, step / radius)
    pts = np.c_[radius * np.cos(th), radius * np.sin(th)]
    if noise:
        pts = pts + np.random.default_rng(seed).normal(0.0, noise, pts.shape)
    return pts


@pytest.mark.parametrize("radius", [0.05, 0.15, 0.4])
def test_circle_roc_within_one_percent_away_from_ends(radius):
    pts = arc(radius, 1.5 * np.pi)
    step = np.linalg.norm(pts[1] - pts[0])
    result = curvature_profile(pts, step, window=9, passes=3)
    inner = slice(30, -30)
    for kappa in (result.kappa_raw, result.kappa_spline, result.kappa_smoothed):
        roc = roc_from_curvature(kappa)[inner]
        np.testing.assert_allclose(np.abs(roc), radius, rtol=0.01)
    # Counter-clockwise arc: left turns, positive curvature.
    assert np.all(result.kappa_smoothed[inner] > 0)


def test_clockwise_arc_has_negative_curvature():
    pts = arc(0.2, np.pi)[::-1].copy()
    assert np.all(menger_curvature(pts)[1:-1] < 0)


def test_derivative_curvature_matches_circumradius_on_smooth_curve():
    t = np.linspace(0, 2 * np.pi, 40000)
    pts = resample(np.c_[0.3 * np.cos(t), 0.1 * np.sin(t)][:35000], 0.002)
    step = np.linalg.norm(pts[1] - pts[0])
    d1 = np.gradient(pts, step, axis=0)
    d2 = np.gradient(d1, step, axis=0)
    k_deriv = derivative_curvature(d1, d2)[5:-5]
    k_menger = menger_curvature(pts)[5:-5]
    np.testing.assert_allclose(k_deriv, k_menger, rtol=0.01, atol=1e-3)


def test_noisy_circle_spline_recovers_radius():
    pts = arc(0.15, 1.5 * np.pi, noise=3e-4)
    step = 0.005
    result = curvature_profile(pts, step, window=9, passes=3)
    assert 2e-4 < result.vertex_sigma < 4e-4
    # Raw curvature of jittered vertices is dominated by noise; the spline is not.
    raw_err = np.std(result.kappa_raw[30:-30] - 1 / 0.15)
    smooth_err = np.std(result.kappa_smoothed[30:-30] - 1 / 0.15)
    assert raw_err > 5.0
    assert smooth_err < 0.5


def test_straight_line_roc_is_capped_not_infinite():
    pts = resample(np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]]), 0.005)
    roc = roc_from_curvature(curvature_profile(pts, 0.005, 9, 3).kappa_smoothed)
    assert np.all(np.isfinite(roc))
    assert np.all(np.abs(roc) == ROC_CAP_M)


def test_vertex_noise_estimates_known_sigma():
    rng = np.random.default_rng(1)
    x = np.linspace(0, 1, 5000)
    pts = np.c_[x, 0.1 * np.sin(3 * x)] + rng.normal(0, 1e-3, (5000, 2))
    assert vertex_noise(pts) == pytest.approx(1e-3, rel=0.05)


@settings(max_examples=40, deadline=None)
@given(
    values=st.lists(st.floats(-100, 100), min_size=3, max_size=200),
    window=st.integers(1, 15),
    passes=st.integers(0, 4),
)
def test_moving_average_preserves_bounds_and_constants(values, window, passes):
    v = np.array(values)
    out = moving_average(v, window, passes)
    assert out.shape == v.shape
    assert out.min() >= v.min() - 1e-9 and out.max() <= v.max() + 1e-9
    np.testing.assert_allclose(moving_average(np.full(len(v), 3.5), window, passes), 3.5)
