"""Bend apexes: the initial fixture candidates at the extrema of smoothed signed curvature.

The prominence rule (documented in README "Bend detection"): a local extremum of the smoothed
signed curvature kappa_s is a bend apex when

1. its prominence exceeds ``NOISE_FACTOR`` times the curve's own noise level, measured as the
   robust roughness of the spline-smoothed curvature times the white-noise gain of the
   moving-average passes (noise that survives smoothing cannot make an apex);
2. its prominence is at least ``RELATIVE_PROMINENCE`` of its own height, so ripples on one broad
   bend merge into a single apex at the strongest point;
3. the bend turns the tangent by at least ``MIN_TURN_RAD``: the integral of kappa_s over the
   bend, between the points where kappa_s falls to half its apex value. A straight stretch or a
   gentle wobble turns by almost nothing and gets no fixture.

Bends of either sign are found (left turns as maxima of kappa_s, right turns as minima).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from core.planning.peaks import find_peaks, half_widths

NOISE_FACTOR = 4.0
RELATIVE_PROMINENCE = 0.3
MIN_TURN_RAD = np.deg2rad(12.0)


class BendApex(NamedTuple):
    """One detected bend.

    Attributes:
        index: Sample index of the apex.
        kappa: Smoothed signed curvature at the apex, in [1/m].
        turn_rad: Tangent turn over the bend's half-height width, in [rad].
        prominence: Prominence of the extremum, in [1/m].
        left: Where the bend's curvature first rises to half the apex value, in samples.
        right: Where it falls below half again, in samples.
    """

    index: int
    kappa: float
    turn_rad: float
    prominence: float
    left: float = 0.0
    right: float = 0.0


def smoothing_noise_gain(window: int, passes: int) -> float:
    """White-noise standard-deviation gain of ``passes`` moving averages of ``window`` samples."""
    if window <= 1 or passes == 0:
        return 1.0
    # The kernel is the box convolved with itself ``passes`` times; by Parseval its norm is that
    # of the box's spectrum to the power ``passes`` (FFT: O(K log K) for any window and passes).
    size = passes * (window - 1) + 1
    spectrum = np.fft.rfft(np.ones(window) / window, n=size) ** passes
    return float(np.linalg.norm(np.fft.irfft(spectrum, n=size)))


def find_bend_apexes(
    kappa_smoothed: np.ndarray, step: float, noise_sigma: float
) -> list[BendApex]:
    """Apexes of the bends of a curve, strongest turn first.

    Args:
        kappa_smoothed: Smoothed signed curvature per sample, in [1/m].  # (N,)
        step: Arc-length spacing of the samples, in [m].
        noise_sigma: Noise level of ``kappa_smoothed`` in [1/m] (see module docstring).

    Returns:
        The accepted apexes sorted by decreasing turn angle.
    """
    apexes: list[BendApex] = []
    for sign in (1.0, -1.0):
        signal = sign * kappa_smoothed
        found = find_peaks(signal, height=0.0, prominence=NOISE_FACTOR * noise_sigma)
        if found.index.size == 0:
            continue
        peaks, heights, prominences = found.index, found.height, found.prominence
        left, right = half_widths(signal, found, rel_height=0.5)
        cumulative = np.concatenate([[0.0], np.cumsum(signal) * step])
        rows = zip(peaks, heights, prominences, left, right, strict=True)
        for peak, height, prom, lo, hi in rows:
            if prom < RELATIVE_PROMINENCE * height:
                continue
            lo_i, hi_i = int(np.floor(lo)), int(np.ceil(hi)) + 1
            turn = float(cumulative[hi_i] - cumulative[lo_i])
            if turn < MIN_TURN_RAD:
                continue
            index = int(peak)
            apexes.append(BendApex(index, float(kappa_smoothed[index]), turn, float(prom),
                                   float(lo), float(hi)))
    apexes.sort(key=lambda a: -a.turn_rad)
    return apexes
