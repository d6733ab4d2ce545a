"""Levenberg-Marquardt IK of the Panda TCP: known answers from forward kinematics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.control.robot_model import RobotModel
from core.errors import ParameterError
from core.motion.ik import IkParams, IkSolver, pose_error, top_down_pose
from core.sim.scene import BoardParams

MM = 1e-3
DEG = math.radians(1.0)


@pytest.fixture(scope="module")
def solver():
    board = BoardParams()
    return IkSolver(RobotModel(board.base_pose("follower")))


def test_top_down_pose_axes():
    T = top_down_pose([0.1, 0.2, 0.3], yaw_rad=math.pi / 6)
    R = T[:3, :3]
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R[:, 0], [math.cos(math.pi / 6), math.sin(math.pi / 6), 0.0])
    np.testing.assert_allclose(R[:, 2], [0.0, 0.0, -1.0])
    np.testing.assert_allclose(T[:3, 3], [0.1, 0.2, 0.3])


def test_reaches_fk_of_random_configurations(solver):
    """Known answer: the target is FK of a random q; any solution must reproduce that pose."""
    rng = np.random.default_rng(7)
    lo, hi = solver.limits
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    reached = 0
    for _ in range(40):
        q_true = mid + rng.uniform(-0.8, 0.8, 7) * half
        T = solver.model.tcp_pose(q_true)
        result = solver.solve(T)
        if not result.converged:
            continue
        reached += 1
        dp, dr = pose_error(T, solver.model.tcp_pose(result.q))
        assert dp < MM and dr < DEG
        assert np.all(result.q >= lo) and np.all(result.q <= hi)
    assert reached >= 38


def test_reaches_top_down_poses_over_the_board(solver):
    rng = np.random.default_rng(11)
    model = solver.model
    margin = solver.params.limit_margin_rad
    for _ in range(30):
        p = [rng.uniform(0.05, 0.65), rng.uniform(0.05, 0.35), rng.uniform(0.02, 0.15)]
        T = top_down_pose(p, yaw_rad=rng.uniform(-math.pi, math.pi))
        result = solver.solve(T, q_ref=np.array([0.0, -0.78, 0.0, -2.36, 0.0, 1.57, 0.78]))
        assert result.converged, p
        T_reached = model.tcp_pose(result.q)
        assert np.linalg.norm(T_reached[:3, 3] - p) < MM
        # The tool axis points down within 1 degree (flange normal to the board).
        assert T_reached[2, 2] < -math.cos(DEG)
        lo, hi = model.arm_limits
        assert np.all(result.q >= lo + margin - 1e-12)
        assert np.all(result.q <= hi - margin + 1e-12)


def test_reference_configuration_is_kept_when_it_solves(solver):
    q_ref = np.array([0.3, -0.5, 0.2, -2.2, 0.1, 1.9, 0.5])
    result = solver.solve(solver.model.tcp_pose(q_ref), q_ref=q_ref)
    assert result.converged and result.seed_index == 0 and result.iterations == 0
    np.testing.assert_array_equal(result.q, q_ref)


def test_solutions_are_distinct_and_sorted_by_distance(solver):
    q_ref = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.78])
    T = top_down_pose([0.35, 0.25, 0.08])
    found = solver.solutions(T, q_ref=q_ref)
    assert len(found) >= 2
    dist = [np.linalg.norm(r.q - q_ref) for r in found]
    assert dist == sorted(dist)
    for i, a in enumerate(found):
        for b in found[i + 1:]:
            assert np.max(np.abs(a.q - b.q)) > 1e-2


def test_unreachable_pose_reports_best_failure(solver):
    result = solver.solve(top_down_pose([0.35, 0.2, 2.0]))
    assert not result.converged
    assert result.position_error_m > 0.5
    assert result.q.shape == (7,) and not result.q.flags.writeable


def test_invalid_arguments_raise(solver):
    with pytest.raises(ParameterError, match="4x4"):
        solver.solve(np.eye(3))
    with pytest.raises(ParameterError, match="q_ref"):
        solver.solve(np.eye(4), q_ref=np.zeros(6))
    with pytest.raises(ParameterError, match="max_iterations"):
        IkParams(max_iterations=0)


def test_converged_reference_descent_ends_the_search(solver):
    """Known answer: a target near q_ref's pose converges from q_ref, in one descent only."""
    q_ref = np.array([0.3, -0.5, 0.2, -2.2, 0.1, 1.9, 0.5])
    T = solver.model.tcp_pose(q_ref)
    T[:3, 3] += [0.01, -0.005, 0.004]
    calls = []
    descend = solver._descend

    def counting(*args):
        calls.append(args[-1])
        return descend(*args)

    solver._descend = counting
    try:
        result = solver.solve(T, q_ref=q_ref)
    finally:
        del solver._descend
    assert result.converged and result.seed_index == 0
    assert calls == [0]
    assert np.max(np.abs(result.q - q_ref)) < 0.1


def test_failed_reference_falls_back_to_the_nearest_other_seed(solver):
    """A reference jammed at joint limits cannot descend; another seed's solution is returned."""
    lo, _ = solver.limits
    T = top_down_pose([0.35, 0.25, 0.08])
    result = solver.solve(T, q_ref=lo)
    assert result.converged and result.seed_index > 0
    nearest = solver.solutions(T, q_ref=lo)[0]  # every seed's solutions, nearest first
    np.testing.assert_array_equal(result.q, nearest.q)
