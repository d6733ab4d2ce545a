"""The fixture count chosen on the rod: every count tried where the rod misses J_s*.

The optimal planner picks the fewest fixtures whose taut chords meet J_s*, and the beam span
model then moves those supports along the shape to lower the rod's J_s
(:mod:`core.planning.beam_spans`). The count is thus set on the chords. Where the rod bows
past a bend, the chords' count can be one too few, and the chords' least-cost layout of the
next count need not be the rod's: a support at a bend's apex serves the chords, while the rod
is best held on both flanks of the bend. Halving the chord threshold (``count_on_rod``) only
walks the chords' own optimum, which, once C(d) leaves no cheaper chord layout, stays at the
same count.

``count_search`` compares the counts on the rod itself. For every fixture count from the
placement's up to the most C(d) admits, two layouts of that count are moved on the rod: the
chords' least-J_s supports of that count (:func:`core.planning.optimal.supports_by_count`) and
supports evenly spaced along the shape. The placement already found is kept unless a candidate
meets J_s* on the rod (and lowers the placement's rod J_s by :data:`MIN_GAIN`); of those, the
fewest fixtures is kept. It runs only where the rod misses J_s*, so a layout that meets it is
never changed, and where no count meets it the layout stays as placed.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from core.planning.bends import BendApex
from core.planning.optimal import closest_gap, support_reasons, supports_by_count

#: Least relative decrease of the rod's J_s for which another layout replaces the placement.
#: The rod model predicts the cable's shape error only to about a millimetre, so a smaller
#: gain would change a layout for nothing the cable would show.
MIN_GAIN = 0.05

#: The rod move of a support set: (sorted supports, reasons) -> (moved, reasons, rod J_s).
OnRod = Callable[[np.ndarray, dict[int, str]], tuple[np.ndarray, dict[int, str], float]]


class Counted(NamedTuple):
    """A layout found by the count search.

    Attributes:
        supports: Sorted sample indices after the rod move, both ends included.  # (K,)
        reasons: Why each inner support is there (``curvature``, ``sag``, ``shape_error``).
        rod_cost: The rod's J_s, in [m^2].
        start: The candidate's supports before the move (the chords' layout).  # (K,)
        source: Which candidate it came from (``placement``, ``chord optimum`` or
            ``evenly spaced``).
    """

    supports: np.ndarray
    reasons: dict[int, str]
    rod_cost: float
    start: np.ndarray
    source: str

    @property
    def fixtures(self) -> int:
        """Inner supports."""
        return int(self.supports.size) - 2


def evenly_spaced(points: np.ndarray, fixtures: int, min_gap_m: float,
                  max_span_m: float) -> np.ndarray | None:
    """``fixtures`` supports evenly spaced in arc length between the ends, None if C(d) fails.

    Args:
        points: Uniformly resampled shape, in [m].  # (N, 2)
        fixtures: Inner supports wanted.
        min_gap_m: Least distance between any two supports but the two ends, in [m].
        max_span_m: Longest chord between consecutive supports, in [m].

    Returns:
        Sorted sample indices (fixtures + 2,) or None.
    """
    n = points.shape[0]
    supports = np.rint(np.linspace(0, n - 1, fixtures + 2)).astype(int)
    if np.unique(supports).size != supports.size:
        return None
    chords = np.linalg.norm(np.diff(points[supports], axis=0), axis=1)
    if (chords.min() < min_gap_m or chords.max() > max_span_m
            or closest_gap(points, supports) < min_gap_m):
        return None
    return supports


def search_counts(points: np.ndarray, step: float, apexes: list[BendApex], *,
                  placed: Counted, on_rod: OnRod, min_gap_m: float, max_span_m: float,
                  threshold: float) -> Counted:
    """The layout of the module docstring's choice among ``placed`` and every count's two.

    Args:
        points: Uniformly resampled shape, in [m].  # (N, 2)
        step: Its sample spacing, in [m].
        apexes: The shape's bend apexes (for the new supports' reasons).
        placed: The placement found so far, already on the rod; the search starts at its count.
        on_rod: The planner's rod move (its span model, holders and C(d)).
        min_gap_m: Gripper size l_g, in [m].
        max_span_m: Longest chord within the sag limit, in [m].
        threshold: J_s* in [m^2].
    """
    candidates = [placed]
    by_count = supports_by_count(points, step, min_gap_m, max_span_m, placed.fixtures)
    for count in sorted(by_count):
        starts = [("chord optimum", by_count[count]),
                  ("evenly spaced", evenly_spaced(points, count, min_gap_m, max_span_m))]
        for source, start in starts:
            if start is None:
                continue
            moved, reasons, cost = on_rod(start, support_reasons(points, start, apexes,
                                                                 max_span_m))
            candidates.append(Counted(moved, reasons, cost, start, source))
    return _chosen(candidates, threshold)


def _chosen(candidates: list[Counted], threshold: float) -> Counted:
    """The placement (``candidates[0]``) unless another meets J_s* and lowers its rod J_s.

    Of the candidates whose rod meets J_s* and lowers the placement's by :data:`MIN_GAIN`,
    the fewest fixtures (then the least rod J_s). Where none meets J_s*, the placement stays:
    a count that only brings the rod nearer J_s* adds fixtures, each one more clip to fix,
    for a shape the paper's test still calls unconverged.
    """
    placed = candidates[0]
    meeting = sorted((c for c in candidates[1:]
                      if c.rod_cost <= threshold and c.rod_cost < placed.rod_cost * (1 - MIN_GAIN)),
                     key=lambda c: (c.fixtures, c.rod_cost))
    return meeting[0] if meeting else placed
