"""Straightening the grasped segment before clip fixing (``straighten``, beyond the paper).

The grasps are pin supports of an elastic rod: between them the cable keeps whatever length
the follower's grasp on S_t and the leader's carry left, and after a failed attempt, a
handover or a pick up that length can exceed the chord by centimetres (the segment loops
behind the clip or bows out in front of it). The paper's stretch takes up only what the arms'
compliance along x' yields to f_s (a few centimetres at most), so such a segment never reads
taut, or meets the clip late, bent around it. Here the excess length is measured on the
perceived S_t (its arc between the two grasps less their chord) and the leader, which holds
the free head, draws out along the clip's axis by it, leaving the stretch a few millimetres.
The draw is force-guarded (:func:`core.tasks.routing.taut.guarded_draw`): it stops once the
estimated pull on the leader along the axis rises (the segment is taut) or the estimated force
changes in any direction (the arm met something), so a look that overstates the excess (the
arms hide the cable next to the grasps, where S_t is bridged) draws no more than the slack.
The look is repeated once, since a loop straightens by sliding over the board.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from core.errors import PlanningError
from core.shape.curve import arc_length, nearest_segment
from core.tasks.routing.goal import FixtureGoal
from core.tasks.routing.taut import guarded_draw

if TYPE_CHECKING:
    from core.tasks.routing.router import Router

#: Excess length left to the stretch's compliance, in [m]; below it nothing moves.
LEFT_TO_STRETCH_M = 0.005
#: Farthest the leader moves out in one round, in [m].
MAX_STEP_M = 0.08
#: Look-and-move rounds.
ROUNDS = 2
#: A grasp further than this from S_t is not on the perceived cable (the look is not used), [m].
ON_CABLE_M = 0.06
#: How far S_t may lie from a held point before the gap counts as cable, in [m]: the fingers
#: hide the cable they hold, and S_t is bridged there.
HIDDEN_M = 0.01


def slack_between_m(shape: np.ndarray, a: np.ndarray, b: np.ndarray) -> float | None:
    """Length of the cable from ``a`` to ``b`` (3,) along ``shape`` (N, 3), less its chord.

    The measured arc, where :func:`core.tasks.routing.taut.excess_length_m` infers the excess
    from a shallow bow: a loop between the grasps is no shallow bow.

    ``a`` and ``b`` are the held points (the grasps hold the cable there, where the camera may
    have lost it): the cable runs from ``a`` to the shape's point nearest it, along the shape,
    and from its point nearest ``b`` to ``b``; a gap of up to ``HIDDEN_M`` to the shape counts
    as none.

    Returns:
        The excess in [m] (>= 0), or None if either point lies more than ``ON_CABLE_M`` from
        the shape.
    """
    shape = np.asarray(shape, dtype=float)
    points = np.array([a, b], dtype=float)
    segment, t = nearest_segment(points, shape)
    nearest = shape[segment] + t[:, None] * (shape[segment + 1] - shape[segment])
    if np.any(np.linalg.norm(points - nearest, axis=1) > ON_CABLE_M):
        return None
    arc = arc_length(shape)
    s = arc[segment] + t * (arc[segment + 1] - arc[segment])
    legs = float(np.maximum(np.linalg.norm(points - nearest, axis=1) - HIDDEN_M, 0.0).sum())
    chord = float(np.linalg.norm(points[1] - points[0]))
    return max(abs(float(s[1] - s[0])) + legs - chord, 0.0)


def straighten(router: Router, goal: FixtureGoal) -> None:
    """Draw the leader out along the clip's axis by the excess length S_t shows between grasps.

    Nothing moves on a failed look, on an excess of at most ``LEFT_TO_STRETCH_M``, or where
    the leader cannot reach the pose out along the axis.
    """
    if not router.params.features.straighten:
        return
    roles = router.state.roles
    for _ in range(ROUNDS):
        shape, failure = router.look()
        if failure is not None:
            return
        state = router.cell.state()
        T_lead = state.arm(roles.leader).T_board_tcp
        held = [state.arm(a).tcp_position + [0.0, 0.0, router.motion.held_dz[a]]
                for a in (roles.follower, roles.leader)]
        excess = slack_between_m(shape, *held)
        if excess is None or excess <= LEFT_TO_STRETCH_M:
            return
        step_m = min(excess - LEFT_TO_STRETCH_M, MAX_STEP_M)
        T_out = T_lead.copy()
        T_out[:2, 3] += step_m * goal.axis_xy
        try:
            router.planner.check_reach(roles.leader, np.array([T_out]))
        except PlanningError:
            return
        drawn_m = guarded_draw(router, roles.leader, goal, step_m)
        router.event("straightened", f"{router.state.fixture}: S_t ran {excess * 1e3:.0f} mm "
                                     f"longer than the grasps' chord; the leader drew out "
                                     f"{drawn_m * 1e3:.0f} mm")
