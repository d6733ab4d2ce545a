"""Shape tracking (paper, "Shape Tracking Skill"): the leader along V*, the follower to S_t.

The leader carries the head along V* at d(M_free, M_fixture) and comes down at ``x'_1``
(eq. 5). The follower's grasp ``x'_2`` is selected on the perceived cable S_t at ``l_p`` from
psi_i, its orientation follows the leader's (eq. 6) with the tilt ``w_y'2`` that keeps it
farthest from the leader and the neighbouring fixtures (eqs. 7-8,
:func:`core.motion.tracking_poses.tracking_poses`); it plans a joint path there with OMPL, first
above the cable at M_free, then comes down on it.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from core.control.robot_model import ARM_DOF
from core.errors import PlanningError
from core.motion.tracking_poses import LEADER_EULER_RAD, SurfacePose, tracking_poses
from core.skills.roles import Role
from core.tasks.route_params import CARRY_GUARD_N, JAM_GUARD_N
from core.tasks.routing.goal import FixtureGoal, expected_grasp_xy, grasp_distance
from core.tasks.routing.paths import turn_z
from core.tasks.trajectory import PoseTrajectory

if TYPE_CHECKING:
    from core.tasks.routing.router import Router

#: Turns of the follower's approach about its tool z tried in order, in [rad] (each also with
#: the half turn): a parallel gripper takes the cable a little askew as well as square.
APPROACH_YAWS_RAD = (0.0, math.radians(20.0), math.radians(-20.0), math.radians(40.0),
                     math.radians(-40.0))
#: IK solutions of the leader's pose at a fixture scored for the follower's room.
LEADER_POSTURES = 8
#: Step and number of the farther grasps the follower tries (``grasp_search``), in [m].
GRASP_SEARCH_STEP_M = 0.02
GRASP_SEARCH_STEPS = 3


def leader_path(router: Router, goal: FixtureGoal, T_from: np.ndarray) -> np.ndarray:
    """The leader's poses (K, 4, 4) from ``T_from`` along V* to ``x'_1``, down at the entry.

    With ``chord_approach`` the walk along V* ends at the follower's expected grasp, and the
    head goes straight from there to ``x'_1``, so the cable from the previous support comes
    down on the line through the mouth rather than around the bend on top of the clip.
    """
    until = None
    if router.params.features.chord_approach:
        until = expected_grasp_xy(goal, router.params)
    leader = router.state.roles.leader
    return router.along_shape(T_from, goal.leader.x, router.motion.entry_tcp_z(leader),
                              goal.leader.tangent, until_xy=until)


def track_leader(router: Router, goal: FixtureGoal) -> None:
    """Shape tracking, leader: carry the head along V* and come down at ``x'_1``."""
    router.motion.node = "shape_tracking"
    router.status("shape tracking: leader")
    leader = router.state.roles.leader
    state = router.cell.state().arm(leader)
    path = leader_path(router, goal, state.T_board_tcp)
    router.planner.check_reach(leader, path)
    postures = None
    if router.params.features.leader_posture:
        q_end = leader_posture(router, goal, path[-1])
        if q_end is not None:
            # The elbow swings to the chosen posture in step with the path.
            blend = np.linspace(0.0, 1.0, len(path))[:, None]
            postures = {leader: (1.0 - blend) * state.q + blend * q_end}
    router.motion.move({leader: PoseTrajectory(path, router.params.speed)}, postures=postures,
                       guard_N=carry_guard_N(router))


def carry_guard_N(router: Router) -> float | None:
    """The force guard of the leader's carries, in [N]: the lowest of those switched on.

    ``carry_guard``'s :data:`CARRY_GUARD_N`, ``jam_guard``'s :data:`JAM_GUARD_N`; None when
    both are off.
    """
    features = router.params.features
    guards = [n for n, on in ((CARRY_GUARD_N, features.carry_guard),
                              (JAM_GUARD_N, features.jam_guard)) if on]
    return min(guards) if guards else None


def leader_posture(router: Router, goal: FixtureGoal, T_end: np.ndarray) -> np.ndarray | None:
    """The leader's joints (7,) [rad] at ``T_end`` that leave the follower the most room.

    The Cartesian impedance leaves the leader's elbow to its posture term, and some postures of
    the same TCP pose put the forearm where the follower's wrist must come down. Each of the
    leader's IK solutions at ``T_end`` is scored by the follower's collision-free IK goals above
    its expected grasp; the best, nearest the present joints among equals, is taken. None if
    the leader has no IK solution there (its move then keeps the home posture).
    """
    roles, planner = router.state.roles, router.planner
    q_now = router.cell.state().arm(roles.leader).q
    candidates = planner.ik[roles.leader].solutions(T_end, q_ref=q_now,
                                                    max_solutions=LEADER_POSTURES)
    if not candidates:
        return None
    above = SurfacePose(expected_grasp_xy(goal, router.params), router.params.free_height_m,
                        LEADER_EULER_RAD, goal.line_xy, router.z_entry).T_board_tcp
    goals = [r.q for yaw in APPROACH_YAWS_RAD[:3] for turn in (0.0, math.pi)
             for r in planner.ik[roles.follower].solutions(
                 above @ turn_z(yaw + turn), q_ref=planner.park_q[roles.follower],
                 max_solutions=2)]
    checker = planner.checker(roles.follower)
    qpos = router.cell.data.qpos.copy()
    adr = router.scene.arms[roles.leader].qpos_adr[:ARM_DOF]
    best, best_key = None, None
    for candidate in candidates:
        qpos[adr] = candidate.q
        checker.sync(qpos)
        free = sum(checker.is_free(q) for q in goals)
        key = (-free, float(np.linalg.norm(candidate.q - q_now)))
        if best_key is None or key < best_key:
            best, best_key = candidate.q, key
    return np.array(best)


def move_follower_to_grasp(router: Router, index: int, goal: FixtureGoal,
                           attempt: int) -> float:
    """Shape tracking, follower: plan to its pose on S_t at l_p from psi_i, then descend.

    With ``grasp_search`` a grasp whose goal the planner cannot reach (most often the
    follower's hand or approach meets the leader's arm, which stands past the clip) is tried
    again ``GRASP_SEARCH_STEP_M`` farther back along the cable, up to ``GRASP_SEARCH_STEPS``
    times, never onto the previous support (:func:`grasp_distance`).

    Returns:
        The perceived height of the cable at the grasp, in [m].

    Raises:
        PlanningError: No grasp distance tried gave a reachable goal.
    """
    router.status("shape tracking: follower")
    observed = router.perceive()
    distances = [grasp_distance(goal, router.params, attempt)]
    if router.params.features.grasp_search:
        for k in range(1, GRASP_SEARCH_STEPS + 1):
            d = grasp_distance(goal, router.params, attempt, extra_m=k * GRASP_SEARCH_STEP_M)
            if d > distances[-1] + 1e-9:
                distances.append(d)
    failures: list[tuple[float, PlanningError]] = []
    for l_p in distances:
        try:
            return _follower_grasp_at(router, index, goal, attempt, observed=observed, l_p=l_p)
        except PlanningError as exc:
            failures.append((l_p, exc))
    if len(failures) == 1:
        raise failures[0][1]
    raise PlanningError("; ".join(f"l_p {l_p * 1e3:.0f} mm: {exc}" for l_p, exc in failures))


def _follower_grasp_at(router: Router, index: int, goal: FixtureGoal, attempt: int, *,
                       observed: np.ndarray, l_p: float) -> float:
    """The follower to its grasp on S_t ``observed`` (N, 3) at ``l_p`` [m] from psi_i."""
    desired = np.array([goal.previous_xy, goal.mouth[:2],
                        goal.mouth[:2] + 2.0 * goal.reach_m * goal.line_xy])
    tracking = dataclasses.replace(router.tracking, grasp_distance_m=l_p,
                                   leader_distance_m=goal.reach_m)
    supports = np.array([goal.previous_xy, goal.mouth[:2]])
    above = tracking_poses(desired, observed[:, :2], supports, 1, params=tracking,
                           phase="moving")
    at = tracking_poses(desired, observed[:, :2], supports, 1, params=tracking,
                        phase="at_fixture")
    grasp = at.follower.T_board_tcp
    nearest = int(np.argmin(np.linalg.norm(observed[:, :2] - grasp[:2, 3], axis=1)))
    cable_z = float(observed[nearest, 2])
    grasp[2, 3] = router.motion.grasp_z(cable_z)
    target = router.grasp_target(index, attempt, grasp)
    approach = above.follower.T_board_tcp
    approach[:2, 3] = target[:2, 3]
    come_down(router, "follower", approach, target)
    return cable_z


def come_down(router: Router, role: Role, approach: np.ndarray, target: np.ndarray,
              wrist_turns_rad: tuple[float, float] | None = None) -> None:
    """Plan the arm in ``role`` to ``approach`` (turned as it must be), then descend.

    ``wrist_turns_rad``: the turns the arm makes after it grasps (see
    :meth:`core.tasks.routing.arm_planning.ArmPlanner.plan_and_move`).
    """
    arm = router.state.roles.arm(role)
    reached = router.planner.plan_and_move(arm, approach, APPROACH_YAWS_RAD, descend_to=target,
                                           wrist_turns_rad=wrist_turns_rad)
    # Down at the cable with the approach's turn (the planner may have chosen another).
    down = reached.copy()
    down[:3, 3] = target[:3, 3]
    router.planner.check_reach(arm, np.array([down]))
    router.motion.move({arm: PoseTrajectory(
        np.array([router.cell.state().arm(arm).T_board_tcp, down]), router.params.speed)})
