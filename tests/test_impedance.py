"""Cartesian impedance: pose error, adaptive stiffness, gripper, and closed-loop responses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.control.adaptive_stiffness import AdaptiveStiffness, AdaptiveStiffnessParams
from core.control.gripper import GripperCommand, GripperController
from core.control.impedance import pose_error, rotation_vector
from core.errors import ParameterError
from core.sim.cell import Cell, CellConfig
from core.sim.cell_state import ArmCommand
from core.sim.scene import build_scene

K_SOFT = np.array([500.0, 500.0, 500.0, 50.0, 50.0, 50.0])


def _rot(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


@pytest.mark.parametrize("angle", [1e-8, 0.3, 2.0, math.pi - 1e-6])
def test_rotation_vector_recovers_axis_angle(angle):
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    np.testing.assert_allclose(rotation_vector(_rot(axis, angle)), axis * angle, atol=1e-6)


def test_pose_error_is_actual_minus_target():
    T, T_target = np.eye(4), np.eye(4)
    T[:3, 3] = [0.1, 0.0, 0.0]
    T[:3, :3] = _rot([0, 0, 1], 0.2)
    np.testing.assert_allclose(pose_error(T, T_target), [0.1, 0, 0, 0, 0, 0.2], atol=1e-12)


def test_adaptive_stiffness_rises_with_error_decays_and_is_bounded():
    params = AdaptiveStiffnessParams()
    law = AdaptiveStiffness(params)
    error = np.array([0.005, 0, 0, 0, 0, 0])
    for _ in range(200):  # 0.2 s of a persistent 5 mm error
        k = law.update(error, np.zeros(6), 1e-3)
    assert k[0] > params.k_min[0] + 300.0
    np.testing.assert_array_equal(k[1:], params.k_min[1:])  # untouched axes stay at the floor
    for _ in range(5000):
        k = law.update(error * 10, np.zeros(6), 1e-3)
    assert k[0] == params.k_max[0]
    for _ in range(3000):  # error gone: forget toward the floor at rate alpha
        k = law.update(np.zeros(6), np.zeros(6), 1e-3)
    expected = params.k_min[0] + (params.k_max[0] - params.k_min[0]) * math.exp(-3.0)
    assert k[0] == pytest.approx(expected, rel=0.02)


def test_adaptive_stiffness_rejects_inverted_bounds():
    with pytest.raises(ParameterError, match="k_max"):
        AdaptiveStiffnessParams(k_min=np.full(6, 10.0), k_max=np.full(6, 5.0))


def test_gripper_closes_gradually_and_limits_force():
    grip = GripperController(initial_width_m=0.08)
    grip.set_command(GripperCommand.grasp(force_N=15.0, speed_m_s=0.1))
    grip.update(0.08, 0.0, 1e-3)
    assert grip.state.setpoint_m == pytest.approx(0.0799)  # one tick of a 0.1 m/s ramp
    for _ in range(2000):  # an object 4 mm wide blocks the fingers
        force = grip.update(0.004, 0.0, 1e-3)
    assert force == pytest.approx(-15.0)
    assert grip.state.grasped


def test_gripper_command_validates_width():
    with pytest.raises(ParameterError, match="width"):
        GripperCommand(width_m=0.1)


@pytest.fixture(scope="module")
def bare_scene():
    return build_scene()


@pytest.mark.slow
def test_step_response_follows_the_critically_damped_prediction(bare_scene):
    cell = Cell(bare_scene)
    dyn = cell._arms["leader"].dyn
    J = dyn.J_tcp
    lam_x = np.linalg.inv(J @ np.linalg.inv(dyn.M) @ J.T)[0, 0]
    omega = math.sqrt(K_SOFT[0] / lam_x)
    T = cell.state().leader.T_board_tcp.copy()
    T[0, 3] += 0.02
    cell.set_command("leader", ArmCommand(T_board_tcp=T, stiffness=K_SOFT))
    errors = np.array([cell.step().leader.tcp_position[0] - T[0, 3] for _ in range(800)])
    t = np.arange(1, 801) * cell.config.control_dt_s
    predicted = -0.02 * (1 + omega * t) * np.exp(-omega * t)  # zeta = 1
    assert np.abs(errors - predicted).max() < 1e-3
    assert abs(errors[-1]) < 2e-4
    assert errors.max() < 1e-4  # no overshoot


@pytest.mark.slow
def test_stationary_deflection_is_force_over_stiffness(bare_scene):
    cell = Cell(bare_scene)
    cell.set_command("follower", ArmCommand(stiffness=K_SOFT))
    p0 = cell.state().follower.tcp_position.copy()
    force = np.array([3.0, -2.0, 5.0])
    cell.apply_wrench("follower", np.r_[force, 0.0, 0.0, 0.0])
    p = cell.run(1.5).follower.tcp_position
    np.testing.assert_allclose(p - p0, force / K_SOFT[:3], atol=2e-4)


@pytest.mark.slow
def test_feed_forward_force_balances_an_equal_external_push(bare_scene):
    cell = Cell(bare_scene)
    p0 = cell.state().leader.tcp_position.copy()
    push = np.array([0.0, 0.0, -4.0, 0.0, 0.0, 0.0])  # the environment pushes down ...
    cell.apply_wrench("leader", push)
    cell.set_command("leader", ArmCommand(stiffness=K_SOFT, wrench=-push))  # ... it pushes back
    p = cell.run(1.0).leader.tcp_position
    np.testing.assert_allclose(p, p0, atol=1e-4)


@pytest.mark.slow
def test_gravity_compensated_arms_hold_pose_within_1mm(bare_scene):
    config = CellConfig()
    cell = Cell(bare_scene, config)
    start = cell.state()
    for arm in ("leader", "follower"):
        cell.set_command(arm, ArmCommand(stiffness=np.zeros(6)))
    end = cell.run(2.0)
    for arm in ("leader", "follower"):
        drift = np.linalg.norm(end.arm(arm).tcp_position - start.arm(arm).tcp_position)
        assert drift < 1e-3
