"""Entry levelling: the held segment brought to the clip's entry height by looks, before the skill.

The arms hold the cable at the entry height at their grasps (:meth:`Motion.entry_tcp_z`), but
where the segment crosses the clip it can lie millimetres off: it sags between the grasps, it
sits a little lower or higher in the fingers than the grasp's look said, and the impedance
springs yield to its pull. The mouth's gap is narrower than the cable, so a cable that meets
the lips more than about a lip radius off their middle is pushed along the lower or upper jaw's
round instead of between the lips, and slides under or over the clip. Here the camera measures
the offset where it matters: S_t's crossing of the clip's middle plane in front of the mouth,
its height against the entry's, and both arms move up or down by it, a bounded step at a time,
until the perceived crossing is within the camera's accuracy or the rounds are spent. Only a
successful look moves the arms; a carried estimate says nothing new about the height.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from core.shape.curve import plane_crossings
from core.sim.clip import ClipHandle
from core.sim.scene import ARM_NAMES

if TYPE_CHECKING:
    from core.tasks.routing.goal import FixtureGoal
    from core.tasks.routing.router import Router

#: Rounds of look and move, in [-].
LEVEL_ROUNDS = 3
#: Height error the rounds stop at, in [m]: the camera's depth accuracy at the clip.
LEVEL_TOLERANCE_M = 0.001
#: Largest move per round, in [m]: a look that is badly off moves the arms only so far.
LEVEL_STEP_MAX_M = 0.006
#: Settling time after each move, in [s].
LEVEL_SETTLE_S = 0.3
#: How far in front of the lip line the crossing is looked for, in [m]: the held segment
#: stands in front of the mouth after the relax.
LEVEL_REACH_M = 0.05


def entry_height_error(clip: ClipHandle, centreline: np.ndarray) -> float | None:
    """Height [m] of ``centreline``'s crossing of ``clip``'s middle plane above its entry.

    The crossing nearest the lip line among those in front of the back wall and at most
    :data:`LEVEL_REACH_M` in front of the mouth; None if the centre line does not cross
    there. Pure geometry of the clip's planned pose and the given centre line (V, 3) [m].
    """
    local = clip.to_clip(centreline)
    crossings = plane_crossings(local, axis=1)  # (K, 3): depth x (+ in front), 0, height z
    near = crossings[(crossings[:, 0] > -clip.params.depth_m)
                     & (crossings[:, 0] < LEVEL_REACH_M)]
    if not len(near):
        return None
    return float(near[int(np.argmin(np.abs(near[:, 0]))), 2])


def level_at_entry(router: Router, goal: FixtureGoal) -> None:
    """Move both arms in z until S_t crosses the clip's plane at the entry height (see module).

    Each round looks once; a failed look or no crossing ends the rounds. Targets never go
    below the lowest TCP height that keeps the fingertips off the board.
    """
    if not router.params.features.entry_level:
        return
    motion = router.motion
    motion.node = "level"
    for _ in range(LEVEL_ROUNDS):
        failures = router.perceiver.stats.failures
        shape = router.perceive()
        if router.perceiver.stats.failures > failures:
            return
        error_m = entry_height_error(goal.clip, shape)
        if error_m is None or abs(error_m) <= LEVEL_TOLERANCE_M:
            return
        step_m = float(np.clip(-error_m, -LEVEL_STEP_MAX_M, LEVEL_STEP_MAX_M))
        state = router.cell.state()
        for arm in ARM_NAMES:
            T = state.arm(arm).T_board_target.copy()
            T[2, 3] = max(T[2, 3] + step_m, motion.on_board_z())
            motion.command(arm, T)
        router.event("levelled", f"{router.state.fixture}: S_t crossed the clip's plane "
                                 f"{error_m * 1e3:+.1f} mm from the entry height; both arms "
                                 f"moved {step_m * 1e3:+.1f} mm")
        motion.idle(LEVEL_SETTLE_S)
