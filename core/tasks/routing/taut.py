"""Drawing the span behind a fixed clip taut (``draw_taut``, an addition beyond the paper).

Pushing the cable into a clip carries it sideways from the mouth into the seat while the cable
behind is held by the previous support, and the stretch tensions only the segment between the
grasps. So the span from the previous support to the new clip can keep more cable than its
chord, and a stiff cable with too much length between two holds bows out of the desired shape.
Once the follower has let go and left, the leader, which still holds the head past the clip,
draws the excess out through the clip along the clip's axis (tail to head), so the pull loads
the seat along the cable and not toward the mouth.

How much to draw comes from the perceived S_t: the span's bow ``h`` off its chord ``c`` (the
previous support to the clip) means an excess length of about ``8 h^2 / (3 c)`` (a shallow
arc). The leader draws that much, looks again, and stops once the bow is within
``TAUT_BOW_M`` (twice the camera's accuracy) or after ``TAUT_ROUNDS`` rounds. A draw also stops
early when the estimated wrench on the leader reads a pull of ``TAUT_GUARD_N`` more than when it
started (the span is taut, or the cable is caught), or a force of ``BLOCKED_N`` in any direction
(the arm met something). A failed look ends the draw (the carried
estimate does not measure a bow). Only perceived and estimated values are read.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from core.tasks.routing.fixing import loaded_clips
from core.tasks.routing.goal import FixtureGoal

if TYPE_CHECKING:
    from core.tasks.routing.router import Router

#: Bow of the perceived span off its chord below which it counts as taut, in [m].
TAUT_BOW_M = 0.004
#: Most look-and-draw rounds per fixture.
TAUT_ROUNDS = 3
#: Most cable drawn in one round, in [m].
TAUT_STEP_MAX_M = 0.02
#: Speed of the leader's target along the clip's axis while it draws, in [m/s].
TAUT_SPEED_M_S = 0.01
#: Rise of the estimated pull on the leader along the axis that ends a draw, in [N].
TAUT_GUARD_N = 1.5
#: Change of the estimated force on the leader in any direction that ends a draw, in [N].
BLOCKED_N = 5.0
#: Hold after a draw (target back at the TCP) before the next look, in [s].
TAUT_SETTLE_S = 0.3


def span_bow(shape_xy: np.ndarray, from_xy: np.ndarray, to_xy: np.ndarray) -> tuple[float, float]:
    """The bow and chord of ``shape_xy``'s (N, 2) span between its points nearest two holds.

    Returns:
        The largest distance of the span's vertices from the chord between the holds, and the
        chord's length, both in [m].
    """
    a, b = np.asarray(from_xy, dtype=float), np.asarray(to_xy, dtype=float)
    i, j = (int(np.argmin(np.linalg.norm(shape_xy - p, axis=1))) for p in (a, b))
    span = shape_xy[min(i, j):max(i, j) + 1]
    ab = b - a
    chord_m = float(np.linalg.norm(ab))
    if chord_m == 0.0 or len(span) < 3:
        return 0.0, chord_m
    t = np.clip((span - a) @ ab / chord_m**2, 0.0, 1.0)
    return float(np.linalg.norm(span - (a + t[:, None] * ab), axis=1).max()), chord_m


def excess_length_m(bow_m: float, chord_m: float) -> float:
    """Length a shallow arc of sagitta ``bow_m`` has beyond its chord ``chord_m``, in [m]."""
    return 8.0 * bow_m**2 / (3.0 * chord_m) if chord_m > 0.0 else 0.0


def draw_taut(router: Router, goal: FixtureGoal) -> None:
    """Draw the cable out through ``goal``'s clip until the perceived span behind it is taut."""
    leader = router.state.roles.leader
    if not router.params.features.draw_taut or not router.motion.holding(leader):
        return
    router.status("drawing the span taut")
    drawn_m, bow_m = 0.0, None
    for _ in range(TAUT_ROUNDS):
        shape, failure = router.look()
        if failure is not None:
            break
        bow_m, chord_m = span_bow(shape[:, :2], goal.previous_xy, goal.clip.hold_world[:2])
        if bow_m <= TAUT_BOW_M:
            break
        length_m = min(excess_length_m(bow_m, chord_m), TAUT_STEP_MAX_M)
        if length_m < TAUT_SPEED_M_S * router.motion.dt_s:  # less than a tick's travel
            break
        drawn_m += guarded_draw(router, leader, goal, length_m)
    bow = "not seen" if bow_m is None else f"{bow_m * 1e3:.1f} mm"
    router.event("drawn_taut", f"{router.state.fixture}: the leader drew {drawn_m * 1e3:.0f} mm "
                               f"out along the clip's axis; the span's last bow {bow}")


def guarded_draw(router: Router, leader: str, goal: FixtureGoal, length_m: float) -> float:
    """Move the leader's target ``length_m`` along the clip's axis, force-guarded; [m] drawn.

    The target moves at ``TAUT_SPEED_M_S`` and stops once the estimated pull on the leader
    along the axis has risen ``TAUT_GUARD_N`` above its value at the start (the cable drawn is
    taut, or caught), or the estimated force has changed by ``BLOCKED_N`` in any direction (the
    arm met something): no more is drawn than perception asked for.
    """
    motion = router.motion
    axis = np.r_[goal.axis_xy, 0.0]
    axis /= np.linalg.norm(axis)
    router.cell.fine_near(loaded_clips(router, goal.clip))
    try:
        state = router.cell.state()
        f_start_N = np.array(state.arm(leader).wrench_estimate[:3])
        pull_start_N = float(-f_start_N @ axis)
        T = state.arm(leader).T_board_target.copy()
        step_m = TAUT_SPEED_M_S * motion.dt_s
        twist = np.r_[TAUT_SPEED_M_S * axis, np.zeros(3)]
        ticks, pull_N, change_N = 0, 0.0, 0.0
        while (ticks < round(length_m / step_m) and pull_N < TAUT_GUARD_N
               and change_N < BLOCKED_N):
            ticks += 1
            T[:3, 3] += step_m * axis
            motion.command(leader, T.copy(), twist)
            state = motion.step()
            f_N = state.arm(leader).wrench_estimate[:3]
            pull_N = float(-f_N @ axis) - pull_start_N
            change_N = float(np.linalg.norm(f_N - f_start_N))
        motion.command(leader, router.cell.state().arm(leader).T_board_tcp)
        motion.idle(TAUT_SETTLE_S)
    finally:
        router.cell.fine_near(None)
    return ticks * step_m
