"""Known answers for the residual-budget smoother of the planner's curvature."""

import numpy as np
import pytest

from core.errors import InputError
from core.planning import smoothing
from core.planning.curvature import derivative_curvature, vertex_noise
from core.planning.smoothing import smooth_samples


def _arc(radius: float, sweep: float, step: float, noise: float = 0.0, seed: int = 0):
    th = np.arange(0.0, sweep, step / radius)
    pts = np.c_[radius * np.cos(th), radius * np.sin(th)]
    return pts + np.random.default_rng(seed).normal(0.0, noise, pts.shape)


def test_zero_budget_keeps_the_samples_and_differences_a_parabola_exactly():
    s = np.arange(20) * 0.01
    pts = np.c_[s, 3.0 * s**2 - s]
    out = smooth_samples(pts, 0.01, 0.0)
    np.testing.assert_array_equal(out.values, pts)
    np.testing.assert_allclose(out.d1, np.c_[np.ones_like(s), 6.0 * s - 1.0], atol=1e-9)
    np.testing.assert_allclose(out.d2, np.c_[np.zeros_like(s), np.full_like(s, 6.0)], atol=1e-6)


def test_a_parabola_is_not_smoothed_whatever_the_budget():
    s = np.arange(50) * 0.005
    pts = np.c_[s, 2.0 * s**2]
    np.testing.assert_allclose(smooth_samples(pts, 0.005, 1e-3).values, pts, atol=1e-9)


def test_the_residual_spends_the_budget():
    pts = _arc(0.2, 2.0, 0.005, noise=5e-4, seed=3)
    budget = pts.size * vertex_noise(pts) ** 2
    out = smooth_samples(pts, 0.005, budget)
    assert np.sum((out.values - pts) ** 2) == pytest.approx(budget, rel=2e-3)


def test_banded_system_matches_the_dense_penalty():
    n, lam = 12, 3.7
    d3 = np.zeros((n - 3, n))
    for r in range(n - 3):
        d3[r, r : r + 4] = [-1.0, 3.0, -3.0, 1.0]
    y = np.random.default_rng(0).normal(size=(n, 2))
    dense = np.linalg.solve(np.eye(n) + lam * d3.T @ d3, y)
    banded = smoothing._smooth(y, smoothing._penalty_bands(n), lam)  # noqa: SLF001
    np.testing.assert_allclose(banded, dense, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_noisy_arc_keeps_its_curvature_to_the_ends(seed):
    radius = 0.15
    pts = _arc(radius, 1.5 * np.pi, 0.005, noise=3e-4, seed=seed)
    out = smooth_samples(pts, 0.005, pts.size * vertex_noise(pts) ** 2)
    kappa = derivative_curvature(out.d1, out.d2)
    np.testing.assert_allclose(np.median(kappa[30:-30]), 1.0 / radius, rtol=0.01)
    # A cubic smoothing spline's natural ends would put zero curvature here.
    np.testing.assert_allclose(kappa[[0, -1]], 1.0 / radius, rtol=0.3)


@pytest.mark.parametrize(
    ("points", "step", "budget"),
    [(np.zeros((3, 2)), 0.01, 0.0), (np.zeros(8), 0.01, 0.0),
     (np.zeros((8, 2)), 0.0, 0.0), (np.zeros((8, 2)), 0.01, -1.0)],
)
def test_bad_input_is_refused(points, step, budget):
    with pytest.raises(InputError):
        smooth_samples(points, step, budget)
