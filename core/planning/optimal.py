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

from collections.abc import Iterator
from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

from core.planning.bends import BendApex
from core.planning.shape_cost import shape_cost
from core.planning.span_table import SpanTable, span_table

#: Re-solves allowed for non-consecutive supports closer than the gripper size.
MAX_REPAIRS = 20
#: Relative J_s difference below which two support counts tie (the DP sums in another order).
_TIE = 1e-9
#: Work bound of one solve, in DP cells per grid point per window^2 (see :func:`_solve`).
WORK_FACTOR = 1.0


class OptimalSupports(NamedTuple):
    """The chosen supports and what the DP found on the way.

    Attributes:
        supports: Sorted sample indices, both ends included; None if no chain satisfies C(d).
        cost: J_s of ``supports`` on every sample, in [m^2] (inf when infeasible).
        converged: Whether ``cost`` is within the threshold.
        history: Least J_s with each fixture count from the fewest feasible up to the chosen
            one, in [m^2].
        warnings: Gripper conflicts between non-consecutive supports that remain, and the
            work bound's note when it stopped the search.
        complete: False when the work bound stopped the search before every support count
            was explored (the layout is then the best of those explored, not proven optimal).
    """

    supports: np.ndarray | None
    cost: float
    converged: bool
    history: tuple[float, ...]
    warnings: tuple[str, ...]
    complete: bool = True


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
    gap = closest_gap(points, result.supports)
    note = (f"two non-consecutive supports are {gap:.3f} m apart, closer than the gripper size "
            f"{min_gap_m:g} m (the shape turns back on itself); no repair keeps C(d)")
    return result._replace(warnings=(*result.warnings, note))


def supports_by_count(points: np.ndarray, step: float, min_gap_m: float, max_span_m: float,
                      first: int) -> dict[int, np.ndarray]:
    """The least-J_s supports with each fixture count from ``first`` up, keyed by that count.

    One layered DP (:func:`_solve`'s layers, under its work bound) traced at every count that
    reaches the shape's end. A count whose supports clash beyond the DP's two-back exclusion
    (a tight U-turn, see the module docstring) is left out rather than repaired: the caller
    compares counts, and a missing one is only a candidate fewer.

    Args:
        points: Uniformly resampled shape, in [m].  # (N, 2)
        step: Its sample spacing, in [m].
        min_gap_m: Gripper size l_g, in [m].
        max_span_m: Longest chord within the sag limit, in [m].
        first: Fewest fixtures (inner supports) wanted.
    """
    table = span_table(points, step, min_gap_m, max_span_m)
    triples = clash_triples(table, points, min_gap_m)
    found: dict[int, np.ndarray] = {}
    for back, end_row in _end_rows(table, triples, np.zeros(table.grid.size, dtype=bool)):
        fixtures = len(back) - 1
        if end_row is None:
            break
        if fixtures < first:
            continue
        supports = table.grid[_trace(back, end_row, table.grid.size)]
        if _closest_clash(points, supports, min_gap_m) is None:
            found[fixtures] = supports
    return found


def _solve(points: np.ndarray, step: float, table: SpanTable, *, triples: ClashTriples,
           banned: np.ndarray, threshold: float) -> OptimalSupports:
    """Layered DP; stops at the first fixture count whose layout reaches ``threshold``.

    Each layer holds only the band of grid points some chain of that many spans reaches, and
    the counts are compared on the table's costs (the supports are traced and scored on every
    sample only for a count that reaches the threshold, and for the result). The work, in DP
    cells, is bounded by :data:`WORK_FACTOR` ``* G * (W + 1)^2``; a search that would need
    more stops with the best layout of the counts it has explored, and says so.
    """
    back: list[_Back] = []
    history: list[float] = []
    chosen: tuple[float, int, np.ndarray] | None = None  # (table cost, layers, end row)
    for back, end_row in _end_rows(table, triples, banned):
        if end_row is None:
            return _truncated(points, step, table, back, history=history, chosen=chosen)
        value = float(end_row.min())
        history.append(value)
        if chosen is None or value < chosen[0] * (1.0 - _TIE):  # fewer fixtures win ties
            chosen = (value, len(back), end_row.copy())
        if value <= threshold:
            supports = table.grid[_trace(back, end_row, table.grid.size)]
            exact = shape_cost(points, supports, step)
            if exact <= threshold:
                return OptimalSupports(supports, exact, True, (*history[:-1], exact), ())
    if chosen is None:
        return OptimalSupports(None, np.inf, False, (), ())
    return _scored(points, step, table, back, history=history, chosen=chosen)


def _end_rows(table: SpanTable, triples: ClashTriples, banned: np.ndarray
              ) -> Iterator[tuple[list[_Back], np.ndarray | None]]:
    """The DP's layers, one more span each: those whose chains reach the shape's end.

    Yields the layers' back pointers so far and the end point's row of finite states, for
    every layer that has one. It stops when no chain goes on; when the work bound,
    :data:`WORK_FACTOR` ``* G * (W + 1)^2`` DP cells, stops it first, it yields the back
    pointers with None as the row.
    """
    g, width = table.grid.size, table.window + 1
    band, budget = _start(table)
    work = 0
    back: list[_Back] = []
    while work <= budget:
        band, record = _layer(band, table.cost, triples, banned)
        work += band.best.size + record.rows.size * width
        back.append(record)
        if band.best.shape[0] == 0:
            return
        if band.lo + band.best.shape[0] < g:
            continue
        end_row = band.best[-1]
        if np.isfinite(end_row.min()):
            yield back, end_row
    yield back, None


def _start(table: SpanTable) -> tuple[_Band, float]:
    """The DP's layer zero (the shape's start at cost 0) and its work bound in DP cells."""
    width = table.window + 1
    band = _Band(0, np.full((1, width), np.inf))
    band.best[0, 0] = 0.0
    return band, WORK_FACTOR * table.grid.size * width * width


def _scored(points: np.ndarray, step: float, table: SpanTable, back: list[_Back], *,
            history: list[float], chosen: tuple[float, int, np.ndarray]) -> OptimalSupports:
    """The chosen count's supports, scored on every sample; history up to that count."""
    value, layers, end_row = chosen
    supports = table.grid[_trace(back[:layers], end_row, table.grid.size)]
    exact = shape_cost(points, supports, step)
    count = history.index(value) + 1
    return OptimalSupports(supports, exact, False, (*history[: count - 1], exact), ())


def _truncated(points: np.ndarray, step: float, table: SpanTable, back: list[_Back], *,
               history: list[float], chosen: tuple[float, int, np.ndarray] | None
               ) -> OptimalSupports:
    """The best layout of the counts explored when the work bound stopped the search."""
    note = (f"the optimal search stopped at its work bound ({WORK_FACTOR:g} x grid x window^2 "
            f"DP cells) after {len(back)} support counts without reaching the threshold; the "
            "layout is the best of those counts, not proven optimal")
    if chosen is None:
        return OptimalSupports(None, np.inf, False, (), (note,), complete=False)
    scored = _scored(points, step, table, back, history=history, chosen=chosen)
    return scored._replace(warnings=(note,), complete=False)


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

    lo: int  # first grid point of the layer's band
    arg: np.ndarray  # (R,) offset o1 into lo + r of the cheapest state there
    rows: np.ndarray  # (P,) points j whose transition by offset ``o2`` excluded some o1
    o2: np.ndarray  # (P,)
    rarg: np.ndarray  # (P,) the offset o1 used there instead


class _Band(NamedTuple):
    """One DP layer's finite states: ``best[r, o]`` is the state at grid point ``lo + r``."""

    lo: int
    best: np.ndarray  # (R, W + 1)


def _layer(band: _Band, cost: np.ndarray, triples: ClashTriples, banned: np.ndarray
           ) -> tuple[_Band, _Back]:
    """One more span: ``new[k, o2]`` = least cost to reach k from k - o2 (inf if none).

    Only the band of reached points is computed: its cost is O(R * W), not O(G * W).
    """
    g, width = cost.shape
    lo, best = band.lo, band.best
    rows_here = best.shape[0]
    arg_band = np.argmin(best, axis=1)
    low = best[np.arange(rows_here), arg_band]
    new_lo = lo + 1
    new_rows = max(0, min(g, lo + rows_here + width - 1) - new_lo)
    new = np.full((new_rows, width), np.inf)
    o2 = np.broadcast_to(np.arange(width)[None, :], (rows_here, width))
    k = np.arange(lo, lo + rows_here)[:, None] + o2
    inside = (k < g) & (o2 > 0) & np.isfinite(low)[:, None]
    new[k[inside] - new_lo, o2[inside]] = (low[:, None] + cost[lo:lo + rows_here])[inside]
    here = (triples.rows >= lo) & (triples.rows < lo + rows_here)
    rows, ro2, rarg = triples.rows[here], triples.o2[here], np.zeros(0, dtype=np.int64)
    if rows.size:
        masked = np.where(triples.forbid[here], np.inf, best[rows - lo])
        rarg = np.argmin(masked, axis=1)
        value = masked[np.arange(rows.size), rarg] + cost[rows, ro2]
        fits = rows + ro2 < g
        new[rows[fits] + ro2[fits] - new_lo, ro2[fits]] = value[fits]
    ban = banned[new_lo:new_lo + new_rows].copy()
    if new_rows and new_lo + new_rows == g:
        ban[-1] = False  # the end is never banned
    new[ban] = np.inf
    finite = np.flatnonzero(np.isfinite(new).any(axis=1))
    record = _Back(lo, arg_band, rows, ro2, rarg)
    if finite.size == 0:
        return _Band(new_lo, new[:0]), record
    first, last = int(finite[0]), int(finite[-1])
    return _Band(new_lo + first, new[first:last + 1]), record


def _trace(back: list[_Back], last: np.ndarray, g: int) -> np.ndarray:
    """Grid indices of the supports of the cheapest state at the last point, in order."""
    k, o = g - 1, int(np.argmin(last))
    path = [k]
    for record in reversed(back):
        j = k - o
        hit = np.flatnonzero((record.rows == j) & (record.o2 == o))
        o_prev = int(record.rarg[hit[0]]) if hit.size else int(record.arg[j - record.lo])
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


def closest_gap(points: np.ndarray, supports: np.ndarray) -> float:
    """Least distance between two non-consecutive supports (the two ends' pair aside), [m].

    Consecutive supports are the span table's to keep apart (every span at least l_g); inf
    when no such pair exists.
    """
    return float(_pair_gaps(points, supports).min(initial=np.inf))
