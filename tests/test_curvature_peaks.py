"""core.planning.peaks and the moving average give exactly what scipy.signal and ndimage give."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.signal import find_peaks as scipy_find_peaks
from scipy.signal import peak_widths

from core.planning.peaks import find_peaks, half_widths, local_maxima


def compare(x: np.ndarray, height: float, prominence: float) -> None:
    ref, props = scipy_find_peaks(x, height=height, prominence=prominence)
    ours = find_peaks(x, height=height, prominence=prominence)
    np.testing.assert_array_equal(ours.index, ref)
    np.testing.assert_allclose(ours.prominence, props["prominences"])
    np.testing.assert_array_equal(ours.left_base, props["left_bases"])
    np.testing.assert_array_equal(ours.right_base, props["right_bases"])
    if ref.size:
        _, _, lo, hi = peak_widths(x, ref, rel_height=0.5, prominence_data=(
            props["prominences"], props["left_bases"], props["right_bases"]))
        ours_lo, ours_hi = half_widths(x, ours, rel_height=0.5)
        np.testing.assert_allclose(ours_lo, lo)
        np.testing.assert_allclose(ours_hi, hi)


@settings(max_examples=200, deadline=None)
@given(values=st.lists(st.integers(-5, 5), min_size=0, max_size=60),
       prominence=st.sampled_from([0.0, 0.5, 2.0]))
def test_matches_scipy_on_signals_with_plateaus(values, prominence):
    compare(np.array(values, dtype=float), 0.0, prominence)


@pytest.mark.parametrize("seed", range(5))
def test_matches_scipy_on_smoothed_noise(seed):
    rng = np.random.default_rng(seed)
    x = np.convolve(rng.standard_normal(3000), np.ones(25) / 25, mode="same")
    compare(x, 0.0, 0.05)


def test_flat_top_counts_once_at_its_middle():
    assert local_maxima(np.array([0.0, 1.0, 2.0, 2.0, 2.0, 2.0, 1.0, 0.0])).tolist() == [3]


@pytest.mark.parametrize("window", [1, 2, 3, 4, 9, 10, 51, 501])
def test_moving_average_matches_scipy_uniform_filter(window):
    from scipy.ndimage import uniform_filter1d  # noqa: PLC0415

    from core.planning.curvature import moving_average  # noqa: PLC0415

    x = np.random.default_rng(window).standard_normal(700)
    expect = x
    for _ in range(3):
        expect = uniform_filter1d(expect, size=window, mode="nearest")
    np.testing.assert_allclose(moving_average(x, window, 3), expect, atol=1e-12)
