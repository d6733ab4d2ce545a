"""Peaks of a 1-D signal with their prominence and half-height width.

The same definitions as ``scipy.signal.find_peaks`` and ``peak_widths`` (tests compare them), in
numpy: importing ``scipy.signal`` costs about a second, more than planning a small shape.

- A peak is a sample higher than both neighbours; on a flat top, the middle sample (the left
  one of the two middles).
- Its left base is the lowest sample between it and the nearest higher sample to its left (or
  the signal's start), the one closest to the peak; the right base likewise. Its prominence is
  its height above the higher of the two bases.
- Its width is measured at ``height - rel_height * prominence``, between the bases, with linear
  interpolation of the crossing points.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Peaks(NamedTuple):
    """Peaks and what :func:`find_peaks` measured at them (all arrays (P,))."""

    index: np.ndarray
    height: np.ndarray
    prominence: np.ndarray
    left_base: np.ndarray
    right_base: np.ndarray


def local_maxima(x: np.ndarray) -> np.ndarray:
    """Indices of strict local maxima; a flat top counts once, at its (left) middle."""
    x = np.asarray(x, dtype=float)
    if x.size < 3:
        return np.zeros(0, dtype=np.int64)
    change = np.flatnonzero(np.diff(x) != 0.0) + 1  # starts of runs, after the first run
    starts = np.r_[0, change]
    ends = np.r_[change - 1, x.size - 1]
    value = x[starts]
    inner = np.arange(1, starts.size - 1)
    peak = inner[(value[inner] > value[inner - 1]) & (value[inner] > value[inner + 1])]
    return (starts[peak] + ends[peak]) // 2


def _nearest_higher(x: np.ndarray, peak: int, side: int) -> int:
    """The nearest index on ``side`` (-1 left, +1 right) of ``peak`` with a higher value.

    -1 (left) or len(x) (right) where there is none. The search widens fourfold from 32
    samples, so a noise peak costs a few short scans and a dominant one O(N).
    """
    n, level, width = x.size, x[peak], 32
    while True:
        if side < 0:
            lo = max(0, peak - width)
            hit = np.flatnonzero(x[lo:peak] > level)
            if hit.size:
                return lo + int(hit[-1])
            if lo == 0:
                return -1
        else:
            hi = min(n, peak + 1 + width)
            hit = np.flatnonzero(x[peak + 1 : hi] > level)
            if hit.size:
                return peak + 1 + int(hit[0])
            if hi == n:
                return n
        width *= 4


def find_peaks(x: np.ndarray, height: float, prominence: float) -> Peaks:
    """Peaks at least ``height`` high and ``prominence`` prominent (scipy's definitions)."""
    x = np.asarray(x, dtype=float)
    peaks = local_maxima(x)
    peaks = peaks[x[peaks] >= height]
    left_base = np.empty(peaks.size, dtype=np.int64)
    right_base = np.empty(peaks.size, dtype=np.int64)
    for k, p in enumerate(int(i) for i in peaks):
        lo, hi = _nearest_higher(x, p, -1), _nearest_higher(x, p, +1)
        left = x[lo + 1 : p + 1][::-1]  # from the peak leftwards
        left_base[k] = p - int(np.argmin(left))
        right = x[p:hi]
        right_base[k] = p + int(np.argmin(right))
    prom = x[peaks] - np.maximum(x[left_base], x[right_base])
    keep = prom >= prominence
    return Peaks(peaks[keep], x[peaks][keep], prom[keep], left_base[keep], right_base[keep])


def half_widths(x: np.ndarray, peaks: Peaks, rel_height: float = 0.5
                ) -> tuple[np.ndarray, np.ndarray]:
    """Interpolated positions (P,), (P,) where each peak falls to its width height."""
    x = np.asarray(x, dtype=float)
    left_ip = np.empty(peaks.index.size)
    right_ip = np.empty(peaks.index.size)
    rows = zip(peaks.index, peaks.prominence, peaks.left_base, peaks.right_base, strict=True)
    for k, (p, prom, lo, hi) in enumerate(rows):
        level = x[p] - prom * rel_height
        below = np.flatnonzero(x[lo : p + 1] <= level)
        i = lo + int(below[-1]) if below.size else lo
        left_ip[k] = i + ((level - x[i]) / (x[i + 1] - x[i]) if x[i] < level else 0.0)
        below = np.flatnonzero(x[p : hi + 1] <= level)
        i = p + int(below[0]) if below.size else hi
        right_ip[k] = i - ((level - x[i]) / (x[i - 1] - x[i]) if x[i] < level else 0.0)
    return left_ip, right_ip
