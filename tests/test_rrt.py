"""MuJoCo collision checks and joint-space planning of the follower around the leader."""

from __future__ import annotations

import gc
import math
import weakref

import numpy as np
import pytest

from core.control.robot_model import RobotModel
from core.errors import ParameterError, PlanningError
from core.motion.collision import CollisionChecker
from core.motion.ik import IkSolver, top_down_pose
from core.motion.pose_planner import PosePlanner
from core.motion.rrt import JointPath, JointPlanner, RrtParams
from core.sim.scene import build_scene

READY = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])
FINE_STEP_RAD = 0.002


@pytest.fixture(scope="module")
def cell():
    scene = build_scene(None, check_reach=False)
    leader, follower = scene.arms["leader"], scene.arms["follower"]
    ik_leader = IkSolver(RobotModel(leader.T_board_base))
    ik_follower = IkSolver(RobotModel(follower.T_board_base))
    return scene, ik_leader, ik_follower


def _checker(cell, clearance_m: float, q_leader: np.ndarray) -> CollisionChecker:
    scene, _, _ = cell
    checker = CollisionChecker(scene.model, scene.arms["follower"], clearance_m=clearance_m)
    checker.set_joints(scene.arms["leader"], q_leader)
    checker.set_fingers(scene.arms["follower"], 0.04)
    return checker


def _follower_q(cell, position_m) -> np.ndarray:
    result = cell[2].solve(top_down_pose(position_m), q_ref=READY)
    assert result.converged
    return result.q


@pytest.mark.slow
def test_hand_in_board_collides_and_ready_pose_is_free(cell):
    checker = _checker(cell, 0.0, READY)
    assert checker.is_free(READY)
    assert checker.contacts(READY) == ()
    q_low = _follower_q(cell, [0.35, 0.3, -0.01])  # the TCP 1 cm below the board top
    assert not checker.is_free(q_low)
    assert "board" in {c.other_geom for c in checker.contacts(q_low)}
    assert all(c.distance_m < 0.0 for c in checker.contacts(q_low))


@pytest.mark.slow
def test_clearance_flags_near_misses_and_leaves_the_cell_model_alone(cell):
    scene = cell[0]
    before = scene.model.geom_contype.copy()
    q_near = _follower_q(cell, [0.35, 0.3, 0.015])  # fingertips a few mm above the board
    assert _checker(cell, 0.0, READY).is_free(q_near)
    assert not _checker(cell, 0.02, READY).is_free(q_near)
    np.testing.assert_array_equal(scene.model.geom_contype, before)


@pytest.mark.slow
def test_leader_body_is_an_obstacle(cell):
    q_leader = cell[1].solve(top_down_pose([0.35, 0.2, 0.1]), q_ref=READY).q
    q_follower = _follower_q(cell, [0.35, 0.2, 0.1])  # the same spot as the leader's hand
    assert _checker(cell, 0.0, READY).is_free(q_follower)
    checker = _checker(cell, 0.0, q_leader)
    assert not checker.is_free(q_follower)
    assert any(c.other_geom.startswith("leader/") for c in checker.contacts(q_follower))


@pytest.mark.slow
def test_a_kept_checker_resynced_answers_bit_for_bit_as_a_fresh_one(cell):
    """The router keeps one checker per arm and syncs it before each plan, not a new one."""
    scene = cell[0]
    leader, follower = scene.arms["leader"], scene.arms["follower"]
    rng = np.random.default_rng(7)
    lo, hi = cell[2].model.arm_limits
    states = rng.uniform(lo, hi, size=(300, 7))
    q_leader = cell[1].solve(top_down_pose([0.35, 0.2, 0.1]), q_ref=READY).q
    qpos_then, qpos_now = np.zeros(scene.model.nq), np.zeros(scene.model.nq)
    qpos_then[list(leader.qpos_adr[:7])] = READY
    qpos_now[list(leader.qpos_adr[:7])] = q_leader
    qpos_now[list(follower.qpos_adr[7:])] = 0.03
    kept = CollisionChecker(scene.model, follower, clearance_m=0.005)
    kept.sync(qpos_then)
    before = [kept.contacts(q) for q in states]
    kept.sync(qpos_now)
    fresh = CollisionChecker(scene.model, follower, clearance_m=0.005)
    fresh.sync(qpos_now)
    now = [fresh.contacts(q) for q in states]
    assert [kept.contacts(q) for q in states] == now  # names and distances, exactly
    assert now != before and sum(map(bool, now)) > 30  # the leader moved, and things collide


@pytest.mark.slow
def test_path_around_the_leader_is_collision_free_at_fine_resolution(cell):
    q_leader = cell[1].solve(top_down_pose([0.35, 0.18, 0.1]), q_ref=READY).q
    checker = _checker(cell, 0.005, q_leader)
    q_a = _follower_q(cell, [0.2, 0.28, 0.08])
    q_b = _follower_q(cell, [0.5, 0.28, 0.08])
    assert checker.is_free(q_a) and checker.is_free(q_b)
    assert not checker.segment_free(q_a, q_b, FINE_STEP_RAD)  # the leader is in the way
    planner = JointPlanner(checker, cell[2].model.arm_limits)
    path = planner.plan(q_a, q_b)
    assert path.method == "aorrtc"
    np.testing.assert_array_equal(path.waypoints[0], q_a)
    np.testing.assert_array_equal(path.waypoints[-1], q_b)
    exact = _checker(cell, 0.0, q_leader)
    states = path.interpolate(FINE_STEP_RAD)
    assert np.max(np.abs(np.diff(states, axis=0))) <= FINE_STEP_RAD + 1e-12
    assert all(exact.is_free(q) for q in states)
    lo, hi = planner.limits
    assert np.all(states >= lo - 1e-12) and np.all(states <= hi + 1e-12)


@pytest.mark.slow
def test_free_straight_segment_skips_sampling(cell):
    checker = _checker(cell, 0.005, READY)
    planner = JointPlanner(checker, cell[2].model.arm_limits)
    q_goal = _follower_q(cell, [0.3, 0.3, 0.1])
    path = planner.plan(READY, q_goal)
    assert path.method == "straight"
    assert path.waypoints.shape == (2, 7)
    assert path.length_rad == pytest.approx(float(np.linalg.norm(q_goal - READY)))


@pytest.mark.slow
def test_goal_in_collision_raises(cell):
    checker = _checker(cell, 0.005, READY)
    planner = JointPlanner(checker, cell[2].model.arm_limits)
    q_low = _follower_q(cell, [0.35, 0.3, -0.01])
    with pytest.raises(PlanningError, match="goal configuration is in collision.*board"):
        planner.plan(READY, q_low)
    with pytest.raises(PlanningError, match="outside the planner's joint limits"):
        planner.plan(READY, np.r_[READY[:3], 0.5, READY[4:]])  # joint 4 must stay < -0.07


@pytest.mark.slow
def test_pose_planner_reaches_the_pose(cell):
    checker = _checker(cell, 0.005, READY)
    planner = PosePlanner(cell[2], JointPlanner(checker, cell[2].model.arm_limits))
    T = top_down_pose([0.4, 0.3, 0.05], yaw_rad=0.3)
    move = planner.plan(READY, T)
    reached = cell[2].model.tcp_pose(move.path.waypoints[-1])
    # Either the target or its half turn about the tool axis (the same parallel grasp).
    assert np.linalg.norm(reached[:3, 3] - T[:3, 3]) < 1e-3
    assert abs(reached[:3, 0] @ T[:3, 0]) > math.cos(math.radians(1.0))
    with pytest.raises(PlanningError, match="collide"):
        planner.plan(READY, top_down_pose([0.35, 0.3, -0.01]))


@pytest.mark.slow
def test_pose_planner_leaves_the_wrist_room_to_turn(cell):
    checker = _checker(cell, 0.005, READY)
    joints = JointPlanner(checker, cell[2].model.arm_limits)
    q_start = _follower_q(cell, [0.4, 0.3, 0.1]).copy()
    q_start[6] = math.radians(150.0)  # joint 7 16 deg from its limit
    T = cell[2].model.tcp_pose(np.r_[q_start, 0.0, 0.0])
    # The start itself solves the target, but its wrist could not turn on with the cable.
    planner = PosePlanner(cell[2], joints)
    roomy = planner.plan(q_start, T, wrist_turns_rad=(0.0, 0.0))
    assert roomy.ik.q[6] == pytest.approx(math.radians(-30.0), abs=math.radians(5.0))
    # An empty-handed move (no turns announced) takes the nearest goal, as does no room.
    assert planner.plan(q_start, T).ik.q[6] == pytest.approx(q_start[6], abs=1e-3)
    nearest = PosePlanner(cell[2], joints, wrist_room_rad=0.0).plan(q_start, T,
                                                                    wrist_turns_rad=(0.0, 0.0))
    assert nearest.ik.q[6] == pytest.approx(q_start[6], abs=1e-3)
    # A carry that will turn the tool 143 deg back about its z: from -30 deg joint 7 would
    # end 7 deg past its limit, from 150 deg 16 deg inside the other one.
    back = planner.plan(q_start, T, wrist_turns_rad=(-2.5, 0.0))
    assert back.ik.q[6] == pytest.approx(q_start[6], abs=math.radians(5.0))
    with pytest.raises(ParameterError, match="wrist_room_rad"):
        PosePlanner(cell[2], joints, wrist_room_rad=-0.1)


@pytest.mark.slow
def test_a_dropped_planner_frees_its_checker(cell):
    """OMPL holds the validity callable: it must not keep the planner and its model copy alive.

    The router makes a checker (a private copy of the cell's model, tens of MB) and a planner
    per planned move; kept alive by a cycle through OMPL, every move's copy stayed in memory.
    """
    q_leader = cell[1].solve(top_down_pose([0.35, 0.18, 0.1]), q_ref=READY).q
    q_a = _follower_q(cell, [0.2, 0.28, 0.08])
    q_b = _follower_q(cell, [0.5, 0.28, 0.08])
    refs = []
    for _ in range(3):
        checker = _checker(cell, 0.005, q_leader)
        planner = JointPlanner(checker, cell[2].model.arm_limits)
        assert planner.plan(q_a, q_b).method == "aorrtc"  # the sampling planner ran
        assert planner.checks > 0
        PosePlanner(cell[2], planner).plan(q_a, cell[2].model.tcp_pose(q_a))
        refs += [weakref.ref(checker), weakref.ref(planner)]
        del checker, planner
    gc.collect()
    assert [r() for r in refs] == [None] * len(refs)


def test_joint_path_interpolation_and_validation():
    waypoints = np.array([np.zeros(7), np.r_[0.1, np.zeros(6)], np.r_[0.1, 0.05, np.zeros(5)]])
    path = JointPath(waypoints, "straight", 0.0)
    states = path.interpolate(0.01)
    assert len(states) == 1 + 10 + 5
    assert path.length_rad == pytest.approx(0.15)
    assert not path.waypoints.flags.writeable
    with pytest.raises(ParameterError, match="waypoints"):
        JointPath(np.zeros((1, 7)), "straight", 0.0)
    with pytest.raises(ParameterError, match="algorithm"):
        RrtParams(algorithm="prm")
    with pytest.raises(ParameterError, match="cost_ratio"):
        RrtParams(cost_ratio=0.5)
