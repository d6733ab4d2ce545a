"""Handing the cable over (an addition beyond the paper): lay the head down, pick it up.

At each fixture the arms take the leader's and follower's roles by the least total reach
(:func:`core.tasks.role_assignment.choose_roles`). When the roles change, the leader lays the
head down on the board past the previous support and parks, and the new leader picks it up
where S_t ends. One arm at a time works at the cable: a handover from hand to hand would bring
both hands within a few centimetres on the short chord past the support, where the taking arm
reaches across the giving one.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from core.errors import PlanningError
from core.motion.tracking_poses import LEADER_EULER_RAD, SurfacePose
from core.tasks.handover import (
    LAY_LINE_CLEARANCE_M,
    LAY_TURNS_RAD,
    PICK_UP_STEP_M,
    head_grasp_indices,
    held_reach,
    lay_down_point,
)
from core.tasks.role_assignment import RoleChoice
from core.tasks.routing.goal import FixtureGoal
from core.tasks.routing.paths import continuous_yaw, unit, wrist_turns
from core.tasks.routing.tracking import (
    APPROACH_YAWS_RAD,
    carry_guard_N,
    come_down,
    leader_path,
)
from core.tasks.trajectory import PoseTrajectory

if TYPE_CHECKING:
    from core.tasks.routing.router import Router

#: Farthest S_t's head end may lie from where the head was laid down and still be believed,
#: in [m]: a released cable springs back a little.
LAID_HEAD_TOLERANCE_M = 0.06


def lay_down_target(router: Router, goal: FixtureGoal) -> tuple[np.ndarray, np.ndarray]:
    """Where the head is laid down and its direction (:func:`handover.lay_down_point`).

    At ``handover_reach_m`` from the previous support, or with ``lay_at_length`` at the
    length of cable the leader holds from it on the perceived S_t
    (:func:`handover.held_reach`), the laid line kept clear of the other clips and turned a
    little off the axis where a clip stands on it.
    """
    index = router.clips.index(goal.clip)
    previous = router.assist if index == 0 else router.clips[index - 1]
    others = np.array([c.entry_world[:2] for c in router.scene.clips if c is not previous])
    if not router.params.features.lay_at_length:
        return lay_down_point(goal.previous_xy, previous.axis_world[:2], goal.mouth[:2],
                              others, board=router.scene.board,
                              reach_m=router.params.handover_reach_m)
    grasp = router.cell.state().arm(router.state.roles.leader).tcp_position
    return lay_down_point(goal.previous_xy, previous.axis_world[:2], goal.mouth[:2], others,
                          board=router.scene.board,
                          reach_m=held_reach(router.perceive(), goal.previous_xy, grasp),
                          line_clearance_m=LAY_LINE_CLEARANCE_M, turns_rad=LAY_TURNS_RAD)


def hand_over(router: Router, goal: FixtureGoal, choice: RoleChoice) -> None:
    """The leader lays the head down past the previous support and parks; the roles swap.

    The new leader then picks the head up (:func:`pick_up_head`). The S_t seen once the giver
    has gone home is kept: it is what the pick up falls back on when an arm hides the head
    later.
    """
    motion, planner = router.motion, router.planner
    motion.node = "handover"
    router.status("handover: lay down")
    giver = router.state.roles.leader
    if not motion.holding(giver):
        # The head already lies on the board (a pick up missed): only the roles change.
        router.state = dataclasses.replace(router.state, roles=choice.roles)
        router.event("handover", f"{router.state.fixture}: the {choice.roles.leader} arm "
                                 "leads (the head lies on the board)")
        return
    down_at, along = lay_down_target(router, goal)
    here = router.cell.state().arm(giver).T_board_tcp
    path = router.along_shape(here, down_at, motion.on_board_z(), along)
    planner.check_reach(giver, path)
    motion.move({giver: PoseTrajectory(path, router.params.speed)},
                guard_N=carry_guard_N(router))
    motion.open(giver)
    laid = router.cell.state().arm(giver).tcp_position.copy()
    motion.lift(giver, 0.0, to_height=motion.z_free_m)
    router.state = dataclasses.replace(router.state, roles=choice.roles, laid_head=laid,
                                       missed_picks=())
    laid_mm = np.round(laid[:2] * 1e3).astype(int).tolist()
    router.event("handover", f"{router.state.fixture}: the {giver} arm laid the head down at "
                             f"{laid_mm} mm; the {choice.roles.leader} arm leads (total reach "
                             f"{choice.reach_m:.2f} m against {choice.other_reach_m:.2f} m)")
    try:
        router.go_home(giver)
    except PlanningError as exc:
        router.event("planning_failed", f"{giver} home after the handover (stays above): {exc}")
    # Looked at with the giver out of the way (parked, or at least lifted).
    router.state = dataclasses.replace(router.state, laid_shape=router.perceive())


def head_estimate(router: Router) -> np.ndarray:
    """S_t (N, 3) [m] whose head end is believed to be the head that lies on the board.

    A head end farther than ``LAID_HEAD_TOLERANCE_M`` from where the head was laid down is not
    believed (an arm hides the head): the S_t seen right after the lay down is used instead,
    and counted as a carried estimate.
    """
    observed = router.perceive()
    laid = router.state.laid_head
    if laid is None or router.state.laid_shape is None:
        return observed
    gap = float(np.linalg.norm(observed[-1, :2] - laid[:2]))
    if gap <= LAID_HEAD_TOLERANCE_M:
        return observed
    router.perceiver.count_carried()
    router.event("perception_carried", f"S_t's head end lies {gap * 1e3:.0f} mm from the laid "
                                       "head: the S_t seen after the lay down is used")
    return router.state.laid_shape


def pick_up_head(router: Router, goal: FixtureGoal) -> None:
    """The leader, empty-handed, picks the head up where S_t ends, as it was held.

    The grasp point is S_t's point a margin from its head end, or further in if the head lies
    off the board (:func:`handover.head_grasp_indices`; with ``clear_descent``, where the arm
    cannot come down there, the points further in). The grasp height is the perceived one.
    The wrist's turns of the carry to ``goal`` (:func:`carry_turns`) are passed to the planner.

    Raises:
        PlanningError: No path to above the head.
        GraspMissed: The fingers closed on nothing.
    """
    motion = router.motion
    motion.node = "grasp"
    router.status("pick up the head")
    leader = router.state.roles.leader
    observed = head_estimate(router)
    candidates = head_grasp_indices(observed, router.scene.board)
    if not router.params.features.clear_descent:
        candidates = candidates[:1]
    if router.params.features.skip_missed:
        candidates = untried(observed, candidates, router.state.missed_picks)
    k = come_down_at_head(router, goal, observed, candidates)
    if not motion.close_gripper(leader, cable_z_m=float(observed[k, 2])):
        missed = (*router.state.missed_picks, (float(observed[k, 0]), float(observed[k, 1])))
        router.state = dataclasses.replace(router.state, missed_picks=missed)
        router.let_go_missed(leader, "the head")
    router.event("setup", f"{router.state.fixture}: the {leader} arm holds the head again")


def come_down_at_head(router: Router, goal: FixtureGoal, observed: np.ndarray,
                      candidates: tuple[int, ...]) -> int:
    """Bring the leader down at the first of ``candidates`` (indices of S_t) it can reach.

    With ``give_way``, when the first point has no move, the other arm (empty-handed) first
    moves behind the board's edge on its side (:meth:`ArmPlanner.give_way`) and the points are
    tried again from the first: a parked arm can stand where the leader's wrist passes on its
    way across the board, and the points further in lie nearer the previous support.

    Returns:
        The index of S_t the leader came down at.

    Raises:
        PlanningError: No point could be reached.
    """
    errors: list[str] = []
    order = list(candidates)
    may_give_way = True  # at most once, and only after the first point had no move
    while order:
        k = order.pop(0)
        tangent = observed[k + 1, :2] - observed[k - 1, :2]
        target = SurfacePose(observed[k, :2], router.motion.grasp_z(observed[k, 2])
                             - router.z_entry, LEADER_EULER_RAD, unit(tangent),
                             router.z_entry).T_board_tcp
        approach = target.copy()
        approach[2, 3] = router.motion.z_free_m
        try:
            come_down(router, "leader", approach, target, carry_turns(router, goal, target))
            return k
        except PlanningError as exc:
            errors.append(str(exc))
        if may_give_way:
            may_give_way = False
            if give_way(router):
                order = list(candidates)
    raise PlanningError(f"no pick up of the head at {len(errors)} points: "
                        + " | ".join(errors))


def give_way(router: Router) -> bool:
    """With ``give_way``, move the empty-handed follower out of the leader's way; True if moved."""
    other = router.state.roles.follower
    if not router.params.features.give_way or router.motion.holding(other):
        return False
    try:
        router.planner.give_way(other, APPROACH_YAWS_RAD)
    except PlanningError as exc:
        router.event("planning_failed", f"the {other} arm could not give way: {exc}")
        return False
    router.event("gave_way", f"{router.state.fixture}: the {other} arm moved behind the "
                             "board's edge on its side for the pick up of the head")
    return True


def untried(observed: np.ndarray, candidates: tuple[int, ...],
            missed_xy: tuple[tuple[float, float], ...]) -> tuple[int, ...]:
    """``candidates`` (indices of S_t (N, 3)) less those within a pick-up step of a miss.

    The same S_t gives the same target, so a pick up that closed on nothing at a point is
    likely to close on nothing there again; the next attempt goes further in along the cable
    (``skip_missed``). If every candidate lies near a miss, all are kept.
    """
    if not missed_xy:
        return candidates
    missed = np.asarray(missed_xy, dtype=float)  # (M, 2)
    far = tuple(k for k in candidates
                if np.linalg.norm(missed - observed[k, :2], axis=1).min() >= PICK_UP_STEP_M)
    return far or candidates


def carry_turns(router: Router, goal: FixtureGoal, T_grasp: np.ndarray) -> tuple[float, float]:
    """The least and most the leader turns about its tool z from ``T_grasp`` to ``goal``.

    The carry along V* (:func:`leader_path`) and the align turn to the clip's axis, relative to
    the grasp pose (4, 4), in [rad].
    """
    carry = leader_path(router, goal, T_grasp)
    aligned = SurfacePose(goal.leader.x, 0.0, LEADER_EULER_RAD, goal.axis_xy,
                          router.z_entry).T_board_tcp
    return wrist_turns(continuous_yaw(np.vstack([carry, aligned[None]])))
