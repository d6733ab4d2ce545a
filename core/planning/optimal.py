"""Optimal support placement by dynamic programming over the resampled samples.

The shape's two ends are supports; the others are chosen among the samples (the grid of
:mod:`core.planning.span_table`) so that every consecutive pair satisfies C(d). The objective is
lexicographic: first the fewest fixtures whose layout reaches J_s <= J_s*, then the least J_s
among those; if no layout reaches J_s*, the least J_s of all (the caller warns).

``best[k][j, o]`` is the least cost of reaching grid point j with k spans, the last from j - o;
one layer per fixture count. The first count whose end cost is within the threshold is the
optimum. C(d) also asks non-consecutive supports to keep the gripper size apart. The DP's state
is the last support and the one before it, so a support too close to the one two back (at a
sharp corner) is excluded exactly (:func:`clash_triples`). Supports further apart can still
clash where the shape turns back on itself (a tight U-turn): such a layout is repaired by
excluding the later support of the closest pair and solving again; what cannot be repaired
within :data:`MAX_REPAIRS` is reported.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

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
    triples = clash_triples(table, points, min_gap_m)
    banned = np.zeros(table.grid.size, dtype=bool)
    result = _solve(points, step, table, triples=triples, banned=banned, threshold=threshold)
    for _ in range(MAX_REPAIRS):
        if result.supports is None:
            break
        clash = _closest_clash(points, result.supports, min_gap_m)
        if clash is None:
            return result
        trial = banned.copy()
        trial[np.searchsorted(table.grid, clash)] = True
        repaired = _solve(points, step, table, triples=triples, banned=trial,
                          threshold=threshold)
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


def _solve(points: np.ndarray, step: float, table: SpanTable, *, triples: ClashTriples,
           banned: np.ndarray, threshold: float) -> OptimalSupports:
    """Layered DP; stops at the first fixture count whose layout reaches ``threshold``."""
    g, w = table.grid.size, table.window
    best = np.full((g, w + 1), np.inf)  # best[j, o]: at j, having come from j - o
    best[0, 0] = 0.0
    back: list[_Back] = []
    history: list[float] = []
    chosen: tuple[float, np.ndarray, int] | None = None
    for _ in range(g - 1):
        best, record = _layer(best, table.cost, triples, banned)
        back.append(record)
        if not np.isfinite(best).any():
            break
        if not np.isfinite(best[-1]).any():
            continue
        supports = table.grid[_trace(back, best[-1], g)]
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


class _Back(NamedTuple):
    """How one layer's states were reached: the predecessor's offset at each point."""

    arg: np.ndarray  # (G,) offset o1 into j of the cheapest state at j
    rows: np.ndarray  # (P,) points j whose transition by offset ``o2`` excluded some o1
    o2: np.ndarray  # (P,)
    rarg: np.ndarray  # (P,) the offset o1 used there instead


def _layer(best: np.ndarray, cost: np.ndarray, triples: ClashTriples, banned: np.ndarray
           ) -> tuple[np.ndarray, _Back]:
    """One more span: ``new[k, o2]`` = least cost to reach k from k - o2 (inf if none)."""
    g, width = cost.shape
    arg = np.argmin(best, axis=1)
    low = best[np.arange(g), arg]
    new = np.full((g, width), np.inf)
    j = np.arange(g)[:, None]
    o2 = np.broadcast_to(np.arange(width)[None, :], (g, width))
    k = j + o2
    inside = (k < g) & np.isfinite(low)[:, None]
    new[k[inside], o2[inside]] = low[:, None].repeat(width, axis=1)[inside] + cost[inside]
    rows, ro2, rarg = triples.rows, triples.o2, np.zeros(0, dtype=np.int64)
    if rows.size:
        masked = np.where(triples.forbid, np.inf, best[rows])
        rarg = np.argmin(masked, axis=1)
        value = masked[np.arange(rows.size), rarg] + cost[rows, ro2]
        new[rows + ro2, ro2] = value
    new[:-1][banned[:-1]] = np.inf
    return new, _Back(arg, rows, ro2, rarg)


def _trace(back: list[_Back], last: np.ndarray, g: int) -> np.ndarray:
    """Grid indices of the supports of the cheapest state at the last point, in order."""
    k, o = g - 1, int(np.argmin(last))
    path = [k]
    for record in reversed(back):
        j = k - o
        hit = np.flatnonzero((record.rows == j) & (record.o2 == o))
        o_prev = int(record.rarg[hit[0]]) if hit.size else int(record.arg[j])
        path.append(j)
        k, o = j, o_prev
    return np.array(path[::-1])


class ClashTriples(NamedTuple):
    """Transitions j -> j + o2 forbidden after arriving at j by offset o1 (grid indices).

    Supports a = j - o1 and k = j + o2 are not consecutive, yet closer than the gripper size.

    Attributes:
        rows: Point j of each restricted transition.  # (P,)
        o2: Its offset.  # (P,)
        forbid: Which arrival offsets o1 are excluded for it.  # (P, W + 1)
    """

    rows: np.ndarray
    o2: np.ndarray
    forbid: np.ndarray


def clash_triples(table: SpanTable, points: np.ndarray, min_gap_m: float) -> ClashTriples:
    """Every pair of feasible consecutive spans whose outer supports are too close."""
    g, w = table.grid.size, table.window
    pts = points[table.grid]
    pairs = cKDTree(pts).query_pairs(min_gap_m * (1.0 - 1e-12), output_type="ndarray")
    empty = ClashTriples(np.zeros(0, int), np.zeros(0, int), np.zeros((0, w + 1), bool))
    if pairs.size == 0:
        return empty
    a, k = pairs.min(axis=1), pairs.max(axis=1)
    keep = (k - a >= 2) & (k - a <= 2 * w) & ~((a == 0) & (k == g - 1))
    a, k = a[keep], k[keep]
    usable = np.flatnonzero(np.isfinite(table.cost).any(axis=0))  # offsets any span can take
    if usable.size == 0:
        return empty
    d = np.arange(int(usable[0]), int(usable[-1]) + 1)[None, :]
    j = a[:, None] + d
    o2 = k[:, None] - j
    ok = (o2 >= 1) & (o2 <= w)
    o1 = np.broadcast_to(d, j.shape)
    ok[ok] &= np.isfinite(table.cost[np.broadcast_to(a[:, None], j.shape)[ok], o1[ok]])
    ok[ok] &= np.isfinite(table.cost[j[ok], o2[ok]])
    if not ok.any():
        return empty
    j, o1, o2 = j[ok], o1[ok], o2[ok]
    keys, group = np.unique(j * (w + 1) + o2, return_inverse=True)
    forbid = np.zeros((keys.size, w + 1), dtype=bool)
    forbid[group, o1] = True
    return ClashTriples(keys // (w + 1), keys % (w + 1), forbid)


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
