"""Optimal support placement by dynamic programming over the resampled samples.

The shape's two ends are supports; the others are chosen among the samples (the grid of
:mod:`core.planning.span_table`) so that every consecutive pair satisfies C(d). The objective is
lexicographic: first the fewest fixtures whose layout reaches J_s <= J_s*, then the least J_s
among those; if no layout reaches J_s*, the least J_s of all (the caller warns).

``best[k][j]`` is the least cost of reaching grid point j with k spans; one layer per fixture
count, each an O(G W) minimum over the window. The first count whose end cost is within the
threshold is the optimum. C(d) checks only consecutive supports; two non-consecutive ones can
still come closer than the gripper size where the shape turns back on itself (a tight U-turn).
Such a layout is repaired by excluding the later support of the closest pair and solving again;
what cannot be repaired within :data:`MAX_REPAIRS` is reported.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from core.planning.bends import BendApex
from core.planning.shape_cost import shape_cost
from core.planning.span_table import SpanTable, span_table

#: Re-solves allowed for non-consecutive supports closer than the gripper size.
MAX_REPAIRS = 20


class OptimalSupports(NamedTuple):
    """The chosen supports and what the DP found on the way.

    Attributes:
        supports: Sorted sample indices, both ends included; None if no chain satisfies C(d).
        cost: J_s of ``supports`` on every sample, in [m^2] (inf when infeasible).
        converged: Whether ``cost`` is within the threshold.
        history: Least J_s with each fixture count from the fewest feasible up to the chosen
            one, in [m^2].
        warnings: Gripper conflicts between non-consecutive supports that remain.
    """

    supports: np.ndarray | None
    cost: float
    converged: bool
    history: tuple[float, ...]
    warnings: tuple[str, ...]


def optimal_supports(points: np.ndarray, step: float, min_gap_m: float, max_span_m: float,
                     threshold: float) -> OptimalSupports:
    """Supports minimising (fixtures to reach ``threshold``, J_s), see the module docstring.

    Args:
        points: Uniformly resampled shape, in [m].  # (N, 2)
        step: Its sample spacing, in [m].
        min_gap_m: Gripper size l_g, in [m].
        max_span_m: Longest chord within the sag limit, in [m].
        threshold: J_s* in [m^2].
    """
    table = span_table(points, step, min_gap_m, max_span_m)
    banned = np.zeros(table.grid.size, dtype=bool)
    result = _solve(points, step, table, banned, threshold)
    for _ in range(MAX_REPAIRS):
        if result.supports is None:
            break
        clash = _closest_clash(points, result.supports, min_gap_m)
        if clash is None:
            return result
        trial = banned.copy()
        trial[np.searchsorted(table.grid, clash)] = True
        repaired = _solve(points, step, table, trial, threshold)
        if repaired.supports is None:
            break
        banned, result = trial, repaired
    if result.supports is None:
        return result
    clash = _closest_clash(points, result.supports, min_gap_m)
    if clash is None:
        return result
    gap = _closest_gap(points, result.supports)
    note = (f"two non-consecutive supports are {gap:.3f} m apart, closer than the gripper size "
            f"{min_gap_m:g} m (the shape turns back on itself); no repair keeps C(d)")
    return result._replace(warnings=(*result.warnings, note))


def _solve(points: np.ndarray, step: float, table: SpanTable, banned: np.ndarray,
           threshold: float) -> OptimalSupports:
    """Layered DP; stops at the first fixture count whose layout reaches ``threshold``."""
    g, cost = table.grid.size, table.cost
    best = np.full(g, np.inf)
    best[0] = 0.0
    back: list[np.ndarray] = []
    history: list[float] = []
    chosen: tuple[float, np.ndarray, int] | None = None
    for _ in range(g - 1):
        best, arg = _layer(best, cost, banned)
        back.append(arg)
        if not np.isfinite(best).any():
            break
        if not np.isfinite(best[-1]):
            continue
        supports = _trace(back, table.grid)
        exact = shape_cost(points, supports, step)
        history.append(exact)
        if chosen is None or exact < chosen[0]:
            chosen = (exact, supports, len(history))
        if exact <= threshold:
            return OptimalSupports(supports, exact, True, tuple(history), ())
    if chosen is None:
        return OptimalSupports(None, np.inf, False, (), ())
    exact, supports, count = chosen
    return OptimalSupports(supports, exact, False, tuple(history[:count]), ())


def support_reasons(points: np.ndarray, supports: np.ndarray, apexes: list[BendApex],
                    max_span_m: float) -> dict[int, str]:
    """Why each inner support is there: ``curvature``, ``sag`` or ``shape_error``.

    ``curvature``: the support nearest a bend apex, if it lies on that bend (where the smoothed
    curvature is at least half the apex value). ``sag``: without it, the chord between its
    neighbours would sag beyond the limit. ``shape_error``: it is there to lower J_s.
    """
    inner = supports[1:-1]
    reasons: dict[int, str] = {}
    for k, i in enumerate(inner, start=1):
        chord = float(np.linalg.norm(points[supports[k + 1]] - points[supports[k - 1]]))
        reasons[int(i)] = "sag" if chord > max_span_m else "shape_error"
    for apex in apexes:
        if inner.size == 0:
            break
        nearest = int(inner[np.argmin(np.abs(inner - apex.index))])
        if apex.left <= nearest <= apex.right:
            reasons[nearest] = "curvature"
    return reasons


def _layer(best: np.ndarray, cost: np.ndarray, banned: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray]:
    """One more span: the least cost (G,) to reach each point and the offset (G,) it came by."""
    g, window = cost.shape[0], cost.shape[1] - 1
    new = np.full(g, np.inf)
    arg = np.zeros(g, dtype=np.int64)
    finite = np.flatnonzero(np.isfinite(best))
    lo, hi = int(finite[0]), int(finite[-1])
    for o in range(1, window + 1):
        if lo + o >= g:
            break
        stop = min(hi, g - 1 - o) + 1
        cand = best[lo:stop] + cost[lo:stop, o]
        target = new[lo + o : stop + o]
        better = cand < target
        target[better] = cand[better]
        arg[lo + o : stop + o][better] = o
    new[:-1][banned[:-1]] = np.inf
    return new, arg


def _trace(back: list[np.ndarray], grid: np.ndarray) -> np.ndarray:
    """Sample indices of the supports reaching the last grid point after len(back) spans."""
    j = grid.size - 1
    path = [j]
    for arg in reversed(back):
        j -= int(arg[j])
        path.append(j)
    return grid[np.array(path[::-1])]


def _pair_gaps(points: np.ndarray, supports: np.ndarray) -> np.ndarray:
    """Distances (S, S) between supports, inf for consecutive ones, the ends' pair and self."""
    p = points[supports]
    d = np.linalg.norm(p[:, None] - p[None], axis=2)
    k = np.arange(supports.size)
    d[np.abs(k[:, None] - k[None]) <= 1] = np.inf
    d[0, -1] = d[-1, 0] = np.inf
    return d


def _closest_clash(points: np.ndarray, supports: np.ndarray, min_gap_m: float) -> int | None:
    """The later inner support (sample index) of the closest pair under the gripper size."""
    d = _pair_gaps(points, supports)
    if d.size == 0 or d.min() >= min_gap_m:
        return None
    a, b = np.unravel_index(np.argmin(d), d.shape)
    later = max(int(a), int(b))
    if later == supports.size - 1:
        later = min(int(a), int(b))
    return int(supports[later])


def _closest_gap(points: np.ndarray, supports: np.ndarray) -> float:
    return float(_pair_gaps(points, supports).min())
