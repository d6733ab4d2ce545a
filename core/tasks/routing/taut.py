"""Drawing the span behind a fixed clip taut (``draw_taut``, an addition beyond the paper).

Pushing the cable into a clip carries it sideways from the mouth into the seat while the cable
behind is held by the previous support, and the stretch tensions only the segment between the
grasps. So the span from the previous support to the new clip is left with more cable than its
chord, and a stiff cable with too much length between two holds bows out of the desired shape
once nothing pulls on it. After the follower has let go, the leader, which still holds the head
past the clip, draws the cable out along the clip's axis (tail to head): the excess slides out
through the clip, until the estimated wrench on the leader reads a pull of
``TAUT_PULL_N`` more than when it started, or the leader has moved ``TAUT_MAX_M``. The
pull is along the clip's axis, so it loads the seat along the cable and not toward the mouth,
and it stays below the force at which the clip-fixing skill reads the cable taut. Then the
target comes back to the TCP, so nothing pulls while the leader moves on. Only the estimated
wrench is read (no simulator truth).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from core.tasks.routing.fixing import loaded_clips
from core.tasks.routing.goal import FixtureGoal

if TYPE_CHECKING:
    from core.tasks.routing.router import Router

#: Pull on the leader along the clip's axis, above the start's, that ends the draw, in [N].
TAUT_PULL_N = 1.0
#: Speed of the leader's target along the clip's axis while it draws, in [m/s].
TAUT_SPEED_M_S = 0.01
#: Farthest the leader's target moves in one draw, in [m].
TAUT_MAX_M = 0.03
#: Hold after the draw (target back at the TCP) before the leader moves on, in [s].
TAUT_SETTLE_S = 0.3


def draw_taut(router: Router, goal: FixtureGoal) -> None:
    """The leader draws the cable out through ``goal``'s clip until the span reads taut."""
    leader = router.state.roles.leader
    if not router.params.features.draw_taut or not router.motion.holding(leader):
        return
    router.status("drawing the span taut")
    motion = router.motion
    axis = np.r_[goal.axis_xy, 0.0]
    axis /= np.linalg.norm(axis)
    router.cell.fine_near(loaded_clips(router, goal.clip))
    try:
        state = router.cell.state()
        pull_start_N = float(-state.arm(leader).wrench_estimate[:3] @ axis)
        T = state.arm(leader).T_board_target.copy()
        step_m = TAUT_SPEED_M_S * motion.dt_s
        twist = np.r_[TAUT_SPEED_M_S * axis, np.zeros(3)]
        ticks = pull_N = 0
        while ticks < round(TAUT_MAX_M / step_m) and pull_N < TAUT_PULL_N:
            ticks += 1
            T[:3, 3] += step_m * axis
            motion.command(leader, T.copy(), twist)
            state = motion.step()
            pull_N = float(-state.arm(leader).wrench_estimate[:3] @ axis) - pull_start_N
        motion.command(leader, router.cell.state().arm(leader).T_board_tcp)
        motion.idle(TAUT_SETTLE_S)
    finally:
        router.cell.fine_near(None)
    router.event("drawn_taut", f"{router.state.fixture}: the leader drew "
                               f"{ticks * step_m * 1e3:.0f} mm out along the clip's axis, pull "
                               f"{pull_N:+.2f} N")
