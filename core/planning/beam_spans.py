"""The beam span model: the cable as an elastic rod through pin supports, and supports moved on it.

The shape cost of eq. 3 takes the cable between two supports as the taut chord joining them.
A clip holds the cable's position but hardly its direction: its seat is wider and deeper than
the cable, so the cable turns in it freely. A stiff cable laid through such clips is an elastic
rod through pin supports, free of moment at its two ends. In small deflection its centre line
is the natural cubic spline through the supports (parametrised by the chord lengths between
them), and a bend at one clip carries into the spans on both sides of it as a bow that no chord
shows. ``span_model="beam"`` (:class:`core.planning.params.PlanParams`) scores a layout by this
rod, moves the supports along the shape to lower it, and turns each clip's axis to the rod's
tangent at its support, so the cable runs straight through the seat it lies in.

The move keeps the number of supports, their order and C(d): every two supports at least the
gripper size apart, every chord within the sag model's longest span. It also keeps working
room: no span is shortened below the gripper size plus ``room_m`` (or below its length before
the move, if that was less). The gripper size is the least spacing at which two arms can still
work between two clips; a move toward a neighbour spends that margin for a few millimetres of
shape. It is a coordinate descent over the inner supports on a fixed ladder of steps along
the shape, so its cost is a bounded number of spline evaluations and its result is
deterministic.

With ``held=True`` the rod's start is held along the shape's start tangent, as by the
direction-holding assistive fixture of ``RouteFeatures.start_holder``: the spline is clamped
there instead of free of moment (natural); its last end stays free.

With a free end (``free_m[1]`` > 0, the planned end holder of ``PlanParams.end_holder``) the
last support is not the shape's end but a holder the descent places up to that far before it:
past its last support the rod carries no load, so it runs on straight along its tangent there,
and the shape's samples beyond the holder are scored against that straight tail. A pin at the
very end lets the last span bow from the bend at the last fixture to an end free of moment;
a holder a few centimetres in lets the rod leave the last fixture straighter and lay its
unloaded tail along the shape's end. A free start (``free_m[0]`` > 0, ``PlanParams.start_on_rod``)
is the same at the start's holder ``A0``: the cable's lead-in from the reserve runs straight
through it, and the samples before it are scored against that straight line.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial import cKDTree

from core.errors import ParameterError
from core.shape.curve import arc_length

#: Samples of the rod's centre line per metre of support polyline when it is scored (0.5 mm).
_ROD_SAMPLES_PER_M = 2000
#: Steps along the shape tried for each inner support, longest first, in [m].
_MOVE_LADDER_M = (0.04, 0.02, 0.01, 0.005)
#: Most sweeps over the inner supports at one step of the ladder.
_SWEEPS_PER_STEP = 4
#: Room beyond the gripper size below which a move does not shorten a span, in [m].
ROOM_M = 0.02


def _rod(supports_xy: np.ndarray,
         held_along: np.ndarray | None = None) -> tuple[CubicSpline, float]:
    """The cubic spline through the supports ((K, 2) [m]) and its last knot.

    The parameter is the cumulative chord length between the supports. Without
    ``held_along`` the spline is natural (K >= 3: pins at the ends); with it (a (2,) unit
    vector, K >= 2) its start is clamped along it (a held start), its last end natural.
    """
    p = np.asarray(supports_xy, dtype=float)
    u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    bc = "natural" if held_along is None else ((1, held_along), (2, np.zeros(2)))
    return CubicSpline(u, p, bc_type=bc), float(u[-1])


def start_tangent(points: np.ndarray) -> np.ndarray:
    """The shape's unit tangent (2,) at its first sample, along the shape.

    Args:
        points: Desired shape samples in [m].  # (N, 2), N >= 2
    """
    p = np.asarray(points, dtype=float)
    return (p[1] - p[0]) / np.linalg.norm(p[1] - p[0])


def rod_through(supports_xy: np.ndarray, held_along: np.ndarray | None = None) -> np.ndarray:
    """The elastic rod's centre line through pin supports: the natural cubic spline.

    With ``held_along`` the spline is clamped at its start along that tangent.

    Args:
        supports_xy: Support points in order along the cable, in [m].  # (K, 2), K >= 2
        held_along: The unit tangent the start is held along (:func:`start_tangent`), or
            None for a free start.  # (2,)

    Returns:
        The centre line sampled densely from the first support to the last, in [m].  # (M, 2)
    """
    p = np.asarray(supports_xy, dtype=float)
    if p.shape[0] == 2 and held_along is None:
        return p
    spline, length = _rod(p, held_along)
    return spline(np.linspace(0.0, length, max(int(length * _ROD_SAMPLES_PER_M), 8)))


def rod_tangents(supports_xy: np.ndarray, held_along: np.ndarray | None = None) -> np.ndarray:
    """The rod's unit tangent at each support (K, 2), along the supports' order.

    Args:
        supports_xy: Support points in order along the cable, in [m].  # (K, 2), K >= 2
        held_along: The start's held tangent, as for :func:`rod_through`.  # (2,)
    """
    p = np.asarray(supports_xy, dtype=float)
    if p.shape[0] == 2 and held_along is None:
        d = np.repeat((p[1] - p[0])[None], 2, axis=0)
    else:
        spline, _ = _rod(p, held_along)
        d = spline(spline.x, 1)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def with_straight_tail(rod: np.ndarray, length_m: float) -> np.ndarray:
    """``rod`` (M, 2) [m] run on straight along its last segment by ``length_m`` (plus 1 cm).

    Past its last support a rod carries no load, so its centre line is the tangent line there;
    the extra centimetre keeps a sample at the shape's very end off the tail's end point.
    """
    t = rod[-1] - rod[-2]
    end = rod[-1] + (length_m + 0.01) * t / np.linalg.norm(t)
    return np.vstack([rod, end[None]])


def rod_deviation(points: np.ndarray, supports: np.ndarray, held: bool = False) -> np.ndarray:
    """Distance of every shape sample to the rod through the supports.

    Args:
        points: Desired shape samples in [m].  # (N, 2)
        supports: Sorted sample indices of the supports, the start included; the last is
            the shape's end or, for a free end, a holder before it (module docstring).  # (K,)
        held: The rod's start is held along the shape's start tangent (module docstring).

    Returns:
        Each sample's distance to the rod's centre line (with its straight tail past a last
        support before the shape's end), in [m].  # (N,)

    Only the two segments at each sample's nearest rod vertex are searched (a k-d tree finds
    it), not the whole polyline as :func:`core.shape.curve.point_to_polyline` does: the rod is
    sampled every 0.5 mm, so this misses the true distance by at most half that, and the
    descent scores many rods per plan, where the whole-polyline search costs N x M.
    """
    supports = np.asarray(supports, dtype=int)
    rod = rod_through(points[supports], start_tangent(points) if held else None)
    if supports[-1] < len(points) - 1:  # a free end: the unloaded tail runs on straight
        rod = with_straight_tail(rod, float(arc_length(points[supports[-1]:])[-1]))
    if supports[0] > 0:  # a free start: so does the lead-in before the first support
        rod = with_straight_tail(rod[::-1], float(arc_length(points[:supports[0] + 1])[-1]))[::-1]
    _, nearest = cKDTree(rod).query(points)
    first = np.clip(np.stack([nearest - 1, nearest]), 0, len(rod) - 2)  # (2, N) segments
    a, ab = rod[first], rod[first + 1] - rod[first]  # (2, N, 2)
    t = np.clip(np.einsum("snd,snd->sn", points - a, ab)
                / np.maximum(np.einsum("snd,snd->sn", ab, ab), 1e-300), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[..., None] * ab), axis=2).min(axis=0)


def rod_cost(points: np.ndarray, supports: np.ndarray, step: float, held: bool = False) -> float:
    """The beam model's shape cost: the integral of :func:`rod_deviation` along the shape, [m^2].

    It has the unit and the meaning of eq. 3's J_s (length times mean deviation), with the
    rod in place of the chords; ``held`` as for :func:`rod_deviation`.
    """
    return float(np.trapezoid(rod_deviation(points, supports, held), dx=step))


def refine_on_rod(points: np.ndarray, supports: np.ndarray, step: float, *,
                  min_gap_m: float, max_span_m: float, room_m: float = ROOM_M,
                  held: bool = False, free_m: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """The supports moved along the shape to lower :func:`rod_cost`, C(d) kept.

    Args:
        points: Desired shape samples in [m], uniform arc-length ``step``.  # (N, 2)
        supports: Sorted sample indices of the supports, both ends included.  # (K,)
        step: Arc-length step of ``points``, in [m].
        min_gap_m: Least distance between any two supports (the gripper size l_g), in [m].
        max_span_m: Longest chord between consecutive supports (the sag limit's span), in [m].
        room_m: Working room beyond ``min_gap_m`` a move keeps in every span (module
            docstring), in [m].
        held: The rod's start is held along the shape's start tangent (module docstring).
        free_m: How far past the shape's start the first support and before its end the last
            may move (planned holders, module docstring), in [m]; 0 keeps that end in place.
            A held start cannot move.

    Returns:
        Sorted sample indices (K,), the first and last supports within ``free_m`` of the
        shape's ends; the input if no move lowers the cost.

    Raises:
        ParameterError: A held start is asked to move.
    """
    limits = _limits(points, supports, step, min_gap_m, (max_span_m, room_m), free_m=free_m,
                     held=held)
    return _descend(points, supports, step, limits, held)[0]


class _Limits(NamedTuple):
    """What a move must keep: C(d), the working room per span, the holders' ranges."""

    min_gap_m: float  # least distance between any two supports
    max_span_m: float  # longest chord between consecutive supports
    shortest_m: np.ndarray  # (K - 1,) least chord per span
    highest_start: int  # the largest sample index the first support may take
    lowest_end: int  # the least sample index the last support may take

    def pinned(self, n: int) -> _Limits:
        """These limits with both ends at the shape's ends (``n`` samples)."""
        return self._replace(highest_start=0, lowest_end=n - 1)


def _limits(points: np.ndarray, supports: np.ndarray, step: float, min_gap_m: float,
            spans: tuple[float, float], *, free_m: tuple[float, float], held: bool) -> _Limits:
    """The limits of a descent from ``supports``; ``spans``: longest and room [m]."""
    max_span_m, room_m = spans
    if held and free_m[0] > 0.0:
        raise ParameterError("a rod held at the shape's start cannot have its start moved")
    chords = np.linalg.norm(np.diff(points[np.asarray(supports, dtype=int)], axis=0), axis=1)
    reach = [int(np.floor(f / step + 1e-9)) for f in free_m]
    return _Limits(min_gap_m, max_span_m, np.minimum(chords, min_gap_m + room_m),
                   reach[0], len(points) - 1 - reach[1])


def _descend(points: np.ndarray, supports: np.ndarray, step: float, limits: _Limits,
             held: bool) -> tuple[np.ndarray, float]:
    """:func:`refine_on_rod`'s descent: the supports and their rod cost.

    With a free end it first descends with both ends where they are, then goes on with them
    free: a descent keeps only moves that lower the cost, so the layout is never costlier than
    the one with the ends pinned.
    """
    best = np.array(supports, dtype=int)
    if limits.highest_start > 0 or limits.lowest_end < len(points) - 1:
        best, _ = _descend(points, best, step, limits.pinned(len(points)), held)
    cost = rod_cost(points, best, step, held)
    for move_m in _MOVE_LADDER_M:
        move = max(int(round(move_m / step)), 1)
        for _ in range(_SWEEPS_PER_STEP):
            best, cost, improved = _sweep(points, best, cost, step, move=move, limits=limits,
                                          held=held)
            if not improved:
                break
    return best, cost


def _sweep(points: np.ndarray, supports: np.ndarray, cost: float, step: float, *, move: int,
           limits: _Limits, held: bool) -> tuple[np.ndarray, float, bool]:
    """One pass over the movable supports, each tried ``move`` samples either way, kept if cheaper.

    The inner supports move; the first and the last too where they may stand inside the shape.
    Returns the supports, their cost and whether any move was kept.
    """
    best, improved = supports, False
    first = 0 if limits.highest_start > 0 else 1
    stop = best.size if limits.lowest_end < len(points) - 1 else best.size - 1
    for k in range(first, stop):
        for delta in (-move, move):
            trial = best.copy()
            trial[k] += delta
            if not _keeps_c_d(points, trial, k, limits):
                continue
            trial_cost = rod_cost(points, trial, step, held)
            if trial_cost < cost - 1e-12:
                best, cost, improved = trial, trial_cost, True
    return best, cost, improved


def moved_on_rod(points: np.ndarray, step: float, supports: np.ndarray,
                 reasons: dict[int, str], *, min_gap_m: float, max_span_m: float,
                 held: bool = False, free_m: tuple[float, float] = (0.0, 0.0),
                 ) -> tuple[np.ndarray, dict[int, str], float]:
    """:func:`refine_on_rod` for the planner: the moved supports, their reasons, the rod's J_s.

    Each support keeps the reason it was placed for (``reasons`` by sample index; the ends
    may have none); ``held`` as for :func:`rod_deviation`, ``free_m`` as for
    :func:`refine_on_rod`.
    """
    limits = _limits(points, supports, step, min_gap_m, (max_span_m, ROOM_M), free_m=free_m,
                     held=held)
    moved, cost = _descend(points, supports, step, limits, held)
    kept = {int(new): reasons[int(old)] for old, new in zip(supports, moved, strict=True)
            if int(old) in reasons}
    return moved, kept, cost


def _keeps_c_d(points: np.ndarray, supports: np.ndarray, k: int, limits: _Limits) -> bool:
    """Whether support ``k`` stays in order, l_g from all others, its spans within bounds.

    The first support stays within ``limits.highest_start`` of the shape's start, the last
    between ``limits.lowest_end`` and the shape's end.
    """
    i = supports[k]
    first, last = k == 0, k == supports.size - 1
    before = -1 if first else supports[k - 1]
    after = len(points) if last else supports[k + 1]
    if not before < i < after or (first and i > limits.highest_start) or (
            last and i < limits.lowest_end):
        return False
    others = np.delete(points[supports], k, axis=0)
    if float(np.linalg.norm(others - points[i], axis=1).min()) < limits.min_gap_m:
        return False
    near = [j for j in (k - 1, k + 1) if 0 <= j < supports.size]
    chords = np.linalg.norm(points[i] - points[supports[near]], axis=1)
    least = limits.shortest_m[[min(j, k) for j in near]]  # span j-k is number min(j, k)
    return bool(chords.max() <= limits.max_span_m and np.all(chords >= least - 1e-12))
