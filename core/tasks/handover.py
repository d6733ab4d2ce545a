"""Handover geometry: where the giving arm lays the cable's head down, where the taker grasps it.

One arm at a time works at the cable (:meth:`core.tasks.routing.Router._hand_over`): the
leader lays the head down on the board past the previous support and parks, and the other arm
picks it up. Both places are computed here from the board, the clips and S_t, in the board
frame, in [m].
"""

from __future__ import annotations

import numpy as np

from core.errors import ParameterError
from core.shape.curve import arc_length, nearest_arc, point_to_polyline, rotated
from core.sim.scene import BoardParams

#: Free cable beyond the leader's grasp at the head, in [m].
HEAD_MARGIN_M = 0.02
#: Least distance of a laid-down head from the board's edges and from other clips, in [m].
LAY_DOWN_EDGE_M = 0.03
LAY_DOWN_CLEARANCE_M = 0.07
#: Farthest the pick up's grasp moves in from the head end to a point on the board, in [m].
#: Past a support whose cable leaves it at an angle to its axis, the laid head springs back
#: toward that line, possibly over the board's edge, where fingers closing at the board's
#: height miss the hanging cable; the pick up then moves in along S_t to a point on the board.
PICK_UP_INSET_M = 0.12
#: Spacing of the further pick-up points tried when one cannot be reached, in [m].
PICK_UP_STEP_M = 0.02
#: Lay-down distances tried, from ``reach_m`` down to this fraction of it.
SHORTEST_REACH = 0.5
#: Cable left slack when the head is laid at the held length (``lay_at_length``), in [m]:
#: S_t's arc length is read at its vertices, and a lay past the held length would draw the
#: cable out through the support.
LAY_SLACK_M = 0.02
#: Shortest lay-down distance at the held length, in [m].
LAY_MIN_M = 0.05
#: Least distance of another clip's entry from the laid cable's line (``lay_at_length``), in
#: [m]: a clip's half-length and the cable's radius, and a margin.
LAY_LINE_CLEARANCE_M = 0.03
#: Turns of the laid line off the support's axis tried at each distance (``lay_at_length``),
#: toward the goal's side first, in [rad]: where a clip stands on the axis within the held
#: length, a line turned a little past it still lays the cable out straight.
LAY_TURNS_RAD = tuple(np.deg2rad((10.0, 20.0, 30.0)))
REACHES_TRIED = 4


def lay_down_point(
    support_xy: np.ndarray,
    support_axis_xy: np.ndarray,
    goal_xy: np.ndarray,
    other_clips_xy: np.ndarray,
    *,
    board: BoardParams,
    reach_m: float,
    line_clearance_m: float = 0.0,
    turns_rad: tuple[float, ...] = (),
) -> tuple[np.ndarray, np.ndarray]:
    """Where the head is laid down (2,) and the cable's direction there (2,), in [m].

    Straight out of the previous support along its axis, toward the next clip's side: laid at
    an angle to it, the stiff cable stores the bend around the clip and springs back when let
    go, away from where the pick up looks for it. The distance is the
    longest of ``reach_m`` and shorter ones (down to half) that keeps the head
    ``LAY_DOWN_EDGE_M`` inside the board and ``LAY_DOWN_CLEARANCE_M`` from the other clips,
    and the line from the support to it ``line_clearance_m`` from them; at each distance the
    axis first, then the axis turned by each of ``turns_rad``, toward the goal's side first;
    if none does, it is laid midway toward ``goal_xy``.

    Args:
        support_xy: Where the previous support holds the cable. # (2,)
        support_axis_xy: That support's axis (either sign). # (2,)
        goal_xy: Where the next clip takes the cable (its mouth). # (2,)
        other_clips_xy: Entries of the clips other than the support. # (K, 2)
        board: The board.
        reach_m: The longest lay-down distance from the support, in [m].
        line_clearance_m: Least distance of the other clips from the laid line, in [m]
            (0: not checked).
        turns_rad: Turns of the laid line off the axis tried after it, in [rad] (> 0).

    Raises:
        ParameterError: A zero axis, a goal on the support or a reach that is not positive.
    """
    support = np.asarray(support_xy, dtype=float)
    goal = np.asarray(goal_xy, dtype=float)
    axis = np.asarray(support_axis_xy, dtype=float)
    span = goal - support
    length = float(np.linalg.norm(span))
    if np.linalg.norm(axis) < 1e-12 or length < 1e-9 or not reach_m > 0.0:
        raise ParameterError(
            f"lay_down_point needs a non-zero axis, a goal off the support and reach_m > 0; "
            f"got axis {axis}, goal {length:.3g} m from the support, reach_m {reach_m}")
    axis = axis / np.linalg.norm(axis)
    if axis @ span < 0.0:
        axis = -axis
    others = np.asarray(other_clips_xy, dtype=float).reshape(-1, 2)
    side = 1.0 if axis[0] * span[1] - axis[1] * span[0] >= 0.0 else -1.0  # the goal's side
    directions = [axis] + [rotated(axis, sign * side * t) for t in turns_rad
                           for sign in (1.0, -1.0)]
    for reach in np.linspace(reach_m, SHORTEST_REACH * reach_m, REACHES_TRIED):
        for direction in directions:
            x = support + reach * direction
            clear = others.size == 0 or (
                np.linalg.norm(others - x, axis=1).min() >= LAY_DOWN_CLEARANCE_M
                and (line_clearance_m == 0.0
                     or point_to_polyline(others, np.array([support, x])).min()
                     >= line_clearance_m))
            if board.inside(x, LAY_DOWN_EDGE_M)[0] and clear:
                return x, direction
    return support + 0.5 * span, span / length


def held_reach(observed: np.ndarray, support_xy: np.ndarray, grasp_xy: np.ndarray) -> float:
    """The lay-down distance at the held length (``lay_at_length``), in [m].

    The held length is S_t's arc length from its point nearest the support to its point
    nearest the grasp, less ``LAY_SLACK_M``, at least ``LAY_MIN_M``. Laid straight out of the
    support at that distance, the cable lies as long as it is between the support and the
    hand; laid closer, the stiff cable buckles into a loop, which springs out when the hand
    opens and carries the head far from where it was laid.

    Args:
        observed: S_t, tail to head, in [m].  # (N, 2+)
        support_xy: The previous support.  # (2,)
        grasp_xy: The giving hand's grasp (its TCP).  # (2,)
    """
    p = np.asarray(observed, dtype=float)
    if p.ndim != 2 or p.shape[1] < 2 or len(p) < 2:
        raise ParameterError(f"observed must be a (N >= 2, 2+) polyline, got {p.shape}")
    held = nearest_arc(p, grasp_xy) - nearest_arc(p, support_xy)
    return max(held - LAY_SLACK_M, LAY_MIN_M)


def head_grasp_index(observed: np.ndarray, board: BoardParams) -> int:
    """Index of the vertex of S_t (N, 3) [m], tail to head, where the head is picked up.

    ``HEAD_MARGIN_M`` from the head end, where every leader holds the cable. If that point
    sprang off the board (the fingers cannot reach under its edge), the last point of S_t at
    least ``LAY_DOWN_EDGE_M`` inside the board, up to ``PICK_UP_INSET_M`` further in; if
    there is none, the margin's point all the same. Never an end vertex: the grasp's
    direction needs a neighbour on each side.
    """
    p = np.asarray(observed, dtype=float)
    if p.ndim != 2 or p.shape[1] < 2 or len(p) < 3:
        raise ParameterError(f"observed must be a (N >= 3, 3) polyline, got {p.shape}")
    arc = arc_length(p)
    at_margin = min(max(int(np.searchsorted(arc, arc[-1] - HEAD_MARGIN_M)), 1), len(p) - 2)
    inside = board.inside(p[:, :2], LAY_DOWN_EDGE_M)
    if inside[at_margin]:
        return at_margin
    within = (arc[-1] - arc) <= HEAD_MARGIN_M + PICK_UP_INSET_M
    candidates = np.flatnonzero(inside & within)
    candidates = candidates[(candidates >= 1) & (candidates < at_margin)]
    return int(candidates[-1]) if candidates.size else at_margin


def head_grasp_indices(observed: np.ndarray, board: BoardParams) -> tuple[int, ...]:
    """Indices of S_t (N, 3), tail to head, where the head may be picked up, best first.

    :func:`head_grasp_index` first, then points further in every ``PICK_UP_STEP_M`` that lie
    ``LAY_DOWN_EDGE_M`` inside the board, within ``HEAD_MARGIN_M + PICK_UP_INSET_M`` of the
    head end: where the fingers cannot come down at the first (a clip stands beside the
    cable there), a point further along the cable may be free.
    """
    first = head_grasp_index(observed, board)
    p = np.asarray(observed, dtype=float)
    arc = arc_length(p)
    inside = board.inside(p[:, :2], LAY_DOWN_EDGE_M)
    out = [first]
    for k in range(first - 1, 0, -1):
        if arc[-1] - arc[k] > HEAD_MARGIN_M + PICK_UP_INSET_M:
            break
        if inside[k] and arc[out[-1]] - arc[k] >= PICK_UP_STEP_M - 1e-9:
            out.append(k)
    return tuple(out)
