"""Every feasible span's shape cost at once: the table the optimal planner's DP reads.

A span joins two candidate supports ``i < j`` of a grid of samples along the shape. It is
feasible when its chord satisfies C(d) (at least the gripper size, at most the sag-limited span)
and the desired segment between them is at most ``ARC_FACTOR`` times the sag-limited span
long: the taut-segment assumption needs the cable to run close to its chord, and a segment more
than twice as long as the longest allowed chord is a U-turn whose cost no layout would pay. This
bounds the DP's window by the sag limit. The span's cost is the trapezoid integral of the
segment's distance to its chord (:func:`core.planning.shape_cost.span_cost`, the same formula).

Grid: every sample while a window holds at most :data:`MAX_WINDOW` of them; for finer steps
every ``stride``-th sample (and the last), so a plan's work stays bounded by about
``n / stride * MAX_WINDOW^2``. With a stride above 1 the costs are integrated on the grid's
points; the planner then scores the chosen supports on every sample.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

#: Longest desired segment of a span, in sag-limited spans (see the module docstring).
ARC_FACTOR = 2.0
#: Most grid points in one span window; sets the DP's resolution on very fine samplings.
MAX_WINDOW = 256


class SpanTable(NamedTuple):
    """Costs of every span on a grid of candidate supports.

    Attributes:
        grid: Sample index of every grid point (first and last sample included).  # (G,)
        cost: ``cost[i, o]`` is the cost of the span from grid point i to i + o, in [m^2];
            inf where infeasible (or past the end); column 0 is unused.  # (G, W + 1)
    """

    grid: np.ndarray
    cost: np.ndarray

    @property
    def window(self) -> int:
        """Largest grid offset a span may have."""
        return self.cost.shape[1] - 1


def grid_stride(n: int, step: float, max_span_m: float) -> int:
    """Samples between grid points: 1 unless a span window would exceed MAX_WINDOW samples."""
    window = math.ceil(ARC_FACTOR * max_span_m / step)
    return max(1, min(n - 1, math.ceil(window / MAX_WINDOW)))


def span_table(points: np.ndarray, step: float, min_gap_m: float, max_span_m: float
               ) -> SpanTable:
    """The cost of every feasible span between grid points.

    The span joining the shape's two ends is exempt from the gripper size (no fixture is
    involved); every other span must be at least ``min_gap_m`` long.

    Args:
        points: Uniformly resampled shape, in [m].  # (N, 2)
        step: Its sample spacing, in [m].
        min_gap_m: Gripper size l_g, in [m].
        max_span_m: Longest chord whose sag is within the limit, in [m].
    """
    n = points.shape[0]
    stride = grid_stride(n, step, max_span_m)
    grid = np.unique(np.r_[np.arange(0, n, stride), n - 1])
    pts = points[grid]
    arc = grid * step
    weight = np.zeros(grid.size)  # trapezoid weight of an interior point of a span
    weight[1:-1] = (arc[2:] - arc[:-2]) / 2.0
    window = max(1, min(grid.size - 1, math.ceil(ARC_FACTOR * max_span_m / (stride * step))))
    feasible = _feasible(pts, arc, window, min_gap_m, max_span_m)
    cost = np.full((grid.size, window + 1), np.inf)
    for o in range(1, window + 1):
        starts = np.flatnonzero(feasible[:, o])
        if starts.size:
            cost[starts, o] = _span_costs(pts, weight, starts, o)
    return SpanTable(grid, cost)


def _feasible(pts: np.ndarray, arc: np.ndarray, window: int, min_gap_m: float,
              max_span_m: float) -> np.ndarray:
    """Which spans (G, W + 1) satisfy C(d) and the arc-length bound (module docstring)."""
    g = pts.shape[0]
    offsets = np.arange(window + 1)
    ends = np.arange(g)[:, None] + offsets[None, :]
    idx = np.minimum(ends, g - 1)
    chord = np.linalg.norm(pts[idx] - pts[:, None, :], axis=2)
    arc_ok = arc[idx] - arc[:, None] <= ARC_FACTOR * max_span_m * (1.0 + 1e-9)
    feasible = (ends < g) & (offsets > 0) & arc_ok & (chord <= max_span_m)
    end_span = bool(feasible[0, -1] and ends[0, -1] == g - 1)
    feasible &= chord >= min_gap_m
    feasible[0, -1] |= end_span  # the ends' own span: no fixture, so no gripper size
    return feasible


def _span_costs(pts: np.ndarray, weight: np.ndarray, starts: np.ndarray, offset: int
                ) -> np.ndarray:
    """Costs (S,) of the spans from each of ``starts`` to the grid point ``offset`` further.

    With r = p - a for the span's start a: the distance from p_k to the chord a-b is
    |r_b x r_k| / |r_b| where p_k projects inside the chord, else that to the nearer end.
    """
    inner = starts[:, None] + np.arange(1, offset)[None, :]  # (S, offset - 1)
    a = pts[starts]
    ab = pts[starts + offset] - a  # (S, 2)
    rx = pts[inner, 0] - a[:, :1]  # (S, k)
    ry = pts[inner, 1] - a[:, 1:]
    len2 = np.sum(ab * ab, axis=1)[:, None]  # (S, 1)
    proj = rx * ab[:, :1] + ry * ab[:, 1:]
    r2 = rx * rx + ry * ry
    cross = rx * ab[:, 1:] - ry * ab[:, :1]
    line2 = cross * cross / np.where(len2 > 0.0, len2, 1.0)
    dist2 = np.where(proj < 0.0, r2, np.where(proj > len2, r2 - 2.0 * proj + len2, line2))
    return np.sum(np.sqrt(np.maximum(dist2, 0.0)) * weight[inner], axis=1)
