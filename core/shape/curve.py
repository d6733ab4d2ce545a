"""Polylines: arc length, resampling, self-intersection, plane crossings, distance, validation.

A desired shape is an open polyline on the harness board (plane M), ``(N, 2)`` in [m], board
frame (x right, y up). Every loader hands its points to :func:`validate_curve`, so the rest of
the pipeline can rely on a finite, simple (non-crossing) curve of positive length.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

from core.errors import ShapeError
from core.shape.noise import vertex_noise
from core.validate import positive

MAX_POINTS = 1_000_000
"""Largest number of input points a shape may have."""

MIN_DISTINCT_POINTS = 3

JITTER_STEPS = 4.0
"""A loop no longer than this many sample steps is drawing jitter, not a loop in the cable.

A hand-drawn stroke wobbles by about its own sampling; where the wobble doubles back, its
polyline crosses itself over two or three samples. A loop the cable could really make spans
many samples. The loaders judge with the drawing's median sample spacing; the planner judges
again on its resampled, smoothed shape with its own step.
"""

JITTER_FRACTION = 0.05
"""Jitter is local: a loop over more than this fraction of the whole curve is never jitter."""


def jitter_loop(step: float, length: float, noise: float = 0.0) -> float:
    """Longest loop that counts as jitter on a curve of ``length`` sampled every ``step``.

    A jitter loop's perimeter is a few steps, each as long as the spacing plus the wobble's
    excursions to either side (``noise``, the vertices' sigma): JITTER_STEPS * (step + 2 noise),
    and never more than JITTER_FRACTION of the curve.
    """
    return min(JITTER_STEPS * (step + 2.0 * noise), JITTER_FRACTION * length)


class Crossing(NamedTuple):
    """Where a polyline crosses (or touches) itself.

    Attributes:
        i: Index of the first segment (from point i to i + 1).
        j: Index of the second segment, ``j >= i + 2``.
        point: A point common to both segments, in the curve's units.  # (2,)
    """

    i: int
    j: int
    point: np.ndarray


def rotated(v: np.ndarray, angle_rad: float) -> np.ndarray:
    """The board-plane vector ``v`` (2,) turned by ``angle_rad`` (counter-clockwise), (2,)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def arc_length(points: np.ndarray) -> np.ndarray:
    """Cumulative arc length along a polyline.

    Args:
        points: Polyline vertices.  # (N, D)

    Returns:
        Arc length of every vertex from the first one, ``s[0] = 0``, in the points' units.  # (N,)
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or len(points) == 0:
        raise ShapeError(f"expected an (N, D) array of points, got shape {points.shape}")
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)])


def nearest_arc(shape: np.ndarray, xy: np.ndarray) -> float:
    """Arc length (m) of the vertex of ``shape`` (N, 2+) nearest ``xy`` in the board plane."""
    p = np.asarray(shape, dtype=float)[:, :2]
    arc = arc_length(p)
    return float(arc[int(np.argmin(np.linalg.norm(p - np.asarray(xy, dtype=float)[:2], axis=1)))])


def resample(points: np.ndarray, step: float) -> np.ndarray:
    """Resample a polyline uniformly in arc length by linear interpolation.

    The number of intervals is the smallest that keeps their length at most ``step`` (and at
    least 2), so the spacing is ``L / n <= step`` exactly uniform, with the first and last
    samples on the polyline's ends.

    Args:
        points: Polyline vertices, consecutive duplicates allowed.  # (N, D)
        step: Largest arc-length spacing of the samples, > 0, in the points' units.

    Returns:
        The resampled polyline, at least 3 samples.  # (M, D)
    """
    step = positive("step", step)
    points = drop_repeats(np.asarray(points, dtype=float))
    s = arc_length(points)
    total = s[-1]
    if total <= 0.0:
        raise ShapeError("cannot resample a curve of zero length")
    # The tolerance keeps an exact multiple of the step from gaining one extra interval.
    n = max(2, math.ceil(total / step * (1.0 - 1e-12)))
    s_new = np.linspace(0.0, total, n + 1)
    out = np.column_stack([np.interp(s_new, s, points[:, k]) for k in range(points.shape[1])])
    out[-1] = points[-1]
    return out


def plane_crossings(points: np.ndarray, axis: int) -> np.ndarray:
    """Where a polyline crosses the plane on which coordinate ``axis`` is zero.

    Args:
        points: Polyline vertices.  # (N, D)
        axis: The coordinate whose zero level is the plane.

    Returns:
        The crossing points, linearly interpolated on each segment whose ends lie on
        opposite sides (a vertex on the plane counts with the side of ``<= 0``), in the
        points' order.  # (K, D)
    """
    points = np.asarray(points, dtype=float)
    i = plane_crossing_segments(points, axis)
    level = points[:, axis]
    w = (level[i] / (level[i] - level[i + 1]))[:, None]
    return points[i] + w * (points[i + 1] - points[i])


def plane_crossing_segments(points: np.ndarray, axis: int) -> np.ndarray:
    """Indices i of the segments (i, i + 1) that :func:`plane_crossings` crosses on, in order.

    Args:
        points: Polyline vertices.  # (N, D)
        axis: The coordinate whose zero level is the plane.

    Returns:
        The first vertex of each crossing segment.  # (K,)
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or not 0 <= axis < points.shape[1]:
        raise ShapeError(f"expected (N, D) points and 0 <= axis < D, got shape {points.shape} "
                         f"and axis {axis}")
    level = points[:, axis]
    return np.flatnonzero((level[:-1] <= 0.0) != (level[1:] <= 0.0))


def drop_repeats(points: np.ndarray) -> np.ndarray:
    """Remove consecutive duplicate vertices (exactly equal rows), keeping the first of each run."""
    points = np.asarray(points, dtype=float)
    if len(points) < 2:
        return points
    keep = np.concatenate([[True], np.any(points[1:] != points[:-1], axis=1)])
    return points[keep]


def find_self_intersection(points: np.ndarray, jitter_m: float = 0.0) -> Crossing | None:
    """Find a place where a planar polyline crosses or touches itself.

    Segments that share a vertex (``j == i + 1``) do not count. Touching and collinear overlap
    count as crossings. Segments are cut into short pieces whose midpoints go into a k-d tree,
    so only nearby pieces are tested: about O(N log N) instead of O(N^2).

    A crossing that closes a loop no longer than ``jitter_m`` (the arc length from the start of
    segment i to the end of segment j) is drawing jitter, not a loop in the cable, and is
    skipped.

    Args:
        points: Polyline vertices; consecutive duplicates are skipped.  # (N, 2)
        jitter_m: Longest loop that counts as jitter, in the points' units (0: none).

    Returns:
        The crossing with the smallest ``(i, j)`` (indices into ``points``), or None.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ShapeError(f"expected an (N, 2) array of points, got shape {p.shape}")
    # A repeated vertex is a zero-length segment that would touch both its neighbours.
    kept = np.flatnonzero(np.concatenate([[True], np.any(p[1:] != p[:-1], axis=1)]))
    p = p[kept]
    if len(p) < 4:
        return None
    a, b = p[:-1], p[1:]
    n_seg = len(a)
    length = np.linalg.norm(b - a, axis=1)
    total = float(length.sum())
    if total <= 0.0:
        return None
    # Piece size: the typical segment, but never so small that splitting long segments into
    # pieces makes more than a few pieces per segment on average.
    piece = max(float(np.median(length)), total / (4.0 * n_seg))
    pairs = _candidate_pairs(a, b, length, piece)
    if len(pairs) == 0:
        return None
    i, j = pairs[:, 0], pairs[:, 1]
    hit = _segments_intersect(a[i], b[i], a[j], b[j])
    if jitter_m > 0.0:
        hit &= _loop_length(a, b, length, i, j) > jitter_m
    if not np.any(hit):
        return None
    i, j = i[hit], j[hit]
    first = np.lexsort((j, i))[0]
    i0, j0 = int(i[first]), int(j[first])
    point = _intersection_point(a[i0], b[i0], a[j0], b[j0])
    # Segment k of the cleaned polyline is segment kept[k + 1] - 1 of the input.
    return Crossing(int(kept[i0 + 1] - 1), int(kept[j0 + 1] - 1), point)


def _candidate_pairs(a: np.ndarray, b: np.ndarray, length: np.ndarray, piece: float) -> np.ndarray:
    """Return pairs ``(i, j)``, ``j >= i + 2``, of segments that may intersect, shape (P, 2)."""
    # Split every segment into pieces no longer than ``piece``; two pieces that share a point
    # have midpoints at most ``piece`` apart, which a k-d tree finds in O(N log N).
    pieces = np.maximum(1, np.ceil(length / piece).astype(np.int64))
    seg = np.repeat(np.arange(len(a)), pieces)
    k = np.arange(len(seg)) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    t_mid = ((k + 0.5) / pieces[seg])[:, None]
    mid = a[seg] + t_mid * (b[seg] - a[seg])
    near = cKDTree(mid).query_pairs(piece * (1.0 + 1e-9), output_type="ndarray")
    i, j = seg[near[:, 0]], seg[near[:, 1]]
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    keep = hi - lo >= 2
    return np.column_stack([lo[keep], hi[keep]])


def _loop_length(a: np.ndarray, b: np.ndarray, length: np.ndarray, i: np.ndarray,
                 j: np.ndarray) -> np.ndarray:
    """Arc length (P,) of the loop that segments i and j close, between their common point.

    Parallel (collinear) pairs get the full length from the start of i to the end of j.
    """
    s = np.concatenate([[0.0], np.cumsum(length)])
    r, q = b[i] - a[i], b[j] - a[j]
    denom = r[:, 0] * q[:, 1] - r[:, 1] * q[:, 0]
    w = a[j] - a[i]
    safe = np.where(denom != 0.0, denom, 1.0)
    t_i = np.where(denom != 0.0, (w[:, 0] * q[:, 1] - w[:, 1] * q[:, 0]) / safe, 0.0)
    t_j = np.where(denom != 0.0, (w[:, 0] * r[:, 1] - w[:, 1] * r[:, 0]) / safe, 1.0)
    start = s[i] + np.clip(t_i, 0.0, 1.0) * length[i]
    return s[j] + np.clip(t_j, 0.0, 1.0) * length[j] - start


def _cross(o: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Return the z component of (p - o) x (q - o), row-wise."""
    return (p[:, 0] - o[:, 0]) * (q[:, 1] - o[:, 1]) - (p[:, 1] - o[:, 1]) * (q[:, 0] - o[:, 0])


def _segments_intersect(
    p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray
) -> np.ndarray:
    """Return, row-wise, whether the closed segments p1-p2 and q1-q2 share a point, (P,) bool."""
    d1 = _cross(q1, q2, p1)
    d2 = _cross(q1, q2, p2)
    d3 = _cross(p1, p2, q1)
    d4 = _cross(p1, p2, q2)
    # The box test decides the collinear case, where every orientation is zero.
    boxes = np.all(
        (np.minimum(p1, p2) <= np.maximum(q1, q2)) & (np.minimum(q1, q2) <= np.maximum(p1, p2)),
        axis=1,
    )
    return (d1 * d2 <= 0.0) & (d3 * d4 <= 0.0) & boxes


def _intersection_point(
    p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray
) -> np.ndarray:
    """Return a point common to two intersecting segments (for collinear ones, a shared end)."""
    r, s = p2 - p1, q2 - q1
    denom = r[0] * s[1] - r[1] * s[0]
    if denom != 0.0:
        t = ((q1[0] - p1[0]) * s[1] - (q1[1] - p1[1]) * s[0]) / denom
        return p1 + min(max(t, 0.0), 1.0) * r
    # Collinear overlap: the overlap starts at an end of one segment lying inside the other.
    for c, lo, hi in ((q1, p1, p2), (q2, p1, p2), (p1, q1, q2)):
        if np.all(np.minimum(lo, hi) <= c) and np.all(c <= np.maximum(lo, hi)):
            return c.copy()
    return p2.copy()


def _distinct_up_to_3(p: np.ndarray) -> int:
    """Count the distinct rows of ``p`` (N >= 1), stopping at 3, in O(N)."""
    other = np.any(p != p[0], axis=1)
    if not other.any():
        return 1
    second = p[np.argmax(other)]
    return 3 if np.any(other & np.any(p != second, axis=1)) else 2


def _magnitude(p: np.ndarray) -> float:
    """Largest absolute coordinate of finite points (1 if all are 0): a unit keeping them <= 1."""
    top = float(np.abs(p).max(initial=0.0))
    return top if top > 0.0 else 1.0


def _refuse_crossing(raw: np.ndarray, p: np.ndarray, source: str) -> None:
    """Raise ShapeError if ``raw`` (input rows; ``p`` without repeats) crosses itself.

    The test is scale-free: judged on the points divided by their largest coordinate, lengths
    and the k-d tree's distances cannot overflow however far out the points lie.
    """
    unit = _magnitude(p)
    seg = np.linalg.norm(np.diff(p / unit, axis=0), axis=1)
    jitter = jitter_loop(float(np.median(seg)), float(seg.sum()), vertex_noise(p / unit))
    crossing = find_self_intersection(raw / unit, jitter)  # numbers the input's rows
    if crossing is not None:
        x, y = crossing.point * unit
        raise ShapeError(
            f"{source}: the shape crosses itself near ({x:.4g}, {y:.4g}) m between samples "
            f"{crossing.i + 1} and {crossing.j + 1}"
        )


def validate_curve(points: np.ndarray, source: str,
                   check: Callable[[np.ndarray, str], None] | None = None) -> np.ndarray:
    """Check that points form a usable open shape and return them cleaned.

    Checks, in order: an ``(N, 2)`` numeric array, at most :data:`MAX_POINTS` points, finite
    values, the caller's ``check``, nonzero length, at least 3 distinct points, open (the ends
    differ) and no self-intersection other than jitter loops (:data:`JITTER_STEPS` of the
    drawing's median sample spacing). Consecutive duplicates are dropped. Sample numbers in
    messages are the 1-based rows of ``points``; a crossing names the first sample of each
    crossing segment.

    Args:
        points: Shape vertices in [m], board frame.  # (N, 2)
        source: What the points came from (usually the file name), used in messages.
        check: The caller's own bounds (e.g. the planner's coordinate range and sample count),
            run on the finite ``(N, 2)`` points before any work that grows with them; it
            raises :class:`ShapeError` to refuse.

    Returns:
        A new float array without consecutive duplicates.  # (M, 2)

    Raises:
        ShapeError: One line naming ``source`` and the problem.
    """
    try:
        p = np.array(points, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{source}: coordinates must be numbers") from None
    if p.ndim != 2 or p.shape[1] != 2:
        raise ShapeError(f"{source}: expected x,y pairs, got an array of shape {p.shape}")
    if len(p) > MAX_POINTS:
        raise ShapeError(f"{source}: has {len(p)} points; at most {MAX_POINTS} are allowed")
    bad = ~np.isfinite(p).all(axis=1)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise ShapeError(
            f"{source}: point {k + 1} ({p[k, 0]:g}, {p[k, 1]:g}) is not finite (NaN or inf)"
        )
    if check is not None:
        check(p, source)
    raw, p = p, drop_repeats(p)
    if len(p) == 0:
        raise ShapeError(f"{source}: has no points; a shape needs at least {MIN_DISTINCT_POINTS}")
    if len(p) == 1:  # without consecutive repeats, any two points span a positive length
        raise ShapeError(f"{source}: the shape has zero length (all points coincide)")
    distinct = _distinct_up_to_3(p)
    if distinct < MIN_DISTINCT_POINTS:
        raise ShapeError(
            f"{source}: has {distinct} distinct points; a shape needs at least "
            f"{MIN_DISTINCT_POINTS}"
        )
    if np.array_equal(p[0], p[-1]):
        raise ShapeError(
            f"{source}: the shape is closed (it ends where it starts); it must be an open curve"
        )
    _refuse_crossing(raw, p, source)
    return p


def point_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance of each point to the nearest point of a polyline (any dimension D).

    Args:
        points: Query points.  # (N, D)
        polyline: Vertices, at least 2.  # (M, D)

    Returns:
        Distances in the points' units.  # (N,)
    """
    p = np.asarray(points, dtype=float)
    polyline = np.asarray(polyline, dtype=float)
    segment, t = nearest_segment(p, polyline)
    nearest = polyline[segment] + t[:, None] * (polyline[segment + 1] - polyline[segment])
    return np.linalg.norm(p - nearest, axis=1)


def nearest_segment(points: np.ndarray, polyline: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index (N,) of each point's nearest polyline segment and the fraction (N,) along it."""
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    denom = np.maximum(np.einsum("sd,sd->s", ab, ab), 1e-300)
    t = np.clip(np.einsum("nsd,sd->ns", points[:, None] - a[None], ab) / denom, 0.0, 1.0)
    nearest = a[None] + t[..., None] * ab[None]
    segment = np.linalg.norm(points[:, None] - nearest, axis=2).argmin(axis=1)
    return segment, t[np.arange(len(points)), segment]
