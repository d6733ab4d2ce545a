"""The cell's fused tick (core/control/tick_kernels.py) against the separate calls it replaces.

The cell runs each arm's impedance law and sensing as one compiled call each on flat buffers;
the public pieces (:meth:`RobotModel.compute`, :meth:`CartesianImpedance.torque`,
:meth:`WrenchEstimator.update`) stay as they were. Here both run side by side on the same
states and must agree exactly, and the snapshot's views keep the frozen-value semantics.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from core.control.impedance import ImpedanceTarget
from core.control.jit import check_arguments
from core.control.robot_model import ARM_DOF, RobotModel
from core.control.tick_kernels import sense_arm
from core.control.wrench_estimator import WrenchEstimator
from core.sim.cell import Cell, CellConfig
from core.sim.cell_state import ArmCommand, ArmState
from core.sim.scene import build_scene

ARMS = ("leader", "follower")


@pytest.fixture(scope="module")
def bare_scene():
    return build_scene()


def test_computed_views_follow_pinocchio_from_call_to_call():
    model = RobotModel()
    views = model.computed_views()
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = np.r_[rng.uniform(-1.0, 1.0, size=7), 0.01, 0.01]
        pin.computeAllTerms(model.model, model.data, q, rng.normal(size=9))
        d, joint = model.data, model.frame_joint
        fresh = (d.M, d.nle, d.g, d.J, d.oMi[joint].rotation, d.oMi[joint].translation)
        for view, now in zip(views, fresh, strict=True):
            np.testing.assert_array_equal(view, now)


@pytest.mark.slow
def test_fused_tick_equals_the_separate_calls(bare_scene):
    """Torques, model terms, poses and wrench estimates equal the public calls' bit for bit."""
    config = CellConfig(estimator=dataclasses.replace(CellConfig().estimator, cutoff_hz=30.0))
    cell = Cell(bare_scene, config)
    models = {a: RobotModel(T_board_base=bare_scene.arms[a].T_board_base) for a in ARMS}
    estimators = {a: WrenchEstimator(config.estimator, config.control_dt_s) for a in ARMS}
    d = cell.data
    for a in ARMS:  # the cell sensed once when made
        h = bare_scene.arms[a]
        dyn = models[a].compute(d.qpos[h.qpos_adr], d.qvel[h.dof_adr])
        estimators[a].update(dyn, d.qvel[h.dof_adr], d.actuator_force[h.arm_actuators])
    cell.set_command("follower", ArmCommand(twist=[0.02, 0.0, -0.01, 0.0, 0.0, 0.1],
                                            adaptive=True))
    cell.apply_wrench("leader", np.array([1.0, -2.0, 3.0, 0.1, 0.2, -0.1]))
    for _ in range(40):
        reference = {}
        for a in ARMS:
            arm = cell._arms[a]
            if not arm.command.adaptive:
                h = bare_scene.arms[a]
                target = ImpedanceTarget(arm.target, np.zeros(6), np.zeros(6), np.zeros(6))
                reference[a] = arm.impedance.torque(
                    arm.dyn, d.qpos[h.qpos_adr[:ARM_DOF]], d.qvel[h.dof_adr[:ARM_DOF]], target,
                    config.stiffness).tau
        state = cell.step()
        for a in ARMS:
            h, arm, snap = bare_scene.arms[a], cell._arms[a], state.arm(a)
            if a in reference:
                np.testing.assert_array_equal(d.ctrl[h.arm_actuators], reference[a])
            dyn = models[a].compute(d.qpos[h.qpos_adr], d.qvel[h.dof_adr])
            wrench = estimators[a].update(dyn, d.qvel[h.dof_adr], d.actuator_force[h.arm_actuators])
            fused = arm.dyn
            for name in ("M", "M_fingers", "M_rows", "nle", "gravity", "damping_torque",
                         "T_board_tcp", "T_board_flange", "J_tcp", "J_flange"):
                np.testing.assert_array_equal(getattr(fused, name), getattr(dyn, name), name)
            np.testing.assert_array_equal(snap.T_board_tcp, dyn.T_board_tcp)
            np.testing.assert_array_equal(snap.wrench_estimate, wrench)
            np.testing.assert_array_equal(snap.tau, d.actuator_force[h.arm_actuators])
            np.testing.assert_array_equal(snap.q, d.qpos[h.qpos_adr[:ARM_DOF]])
    assert np.any(state.leader.wrench_true != 0.0)


@pytest.mark.slow
def test_snapshot_views_are_frozen_values(bare_scene):
    cell = Cell(bare_scene)
    state = cell.step()
    arm = state.leader
    assert isinstance(arm, ArmState)
    q = arm.q.copy()
    with pytest.raises(ValueError):
        arm.q.setflags(write=True)  # a view of a frozen buffer stays read-only
    with pytest.raises(dataclasses.FrozenInstanceError):
        arm.q = q
    cell.run(0.02)
    np.testing.assert_array_equal(arm.q, q)
    assert arm.q is arm.q  # made once
    copy = dataclasses.replace(arm, name="other")
    np.testing.assert_array_equal(copy.T_board_target, arm.T_board_target)
    assert "wrench_estimate" in repr(arm)
    with pytest.raises(AttributeError):
        arm.not_a_field  # noqa: B018


def test_check_arguments_rejects_what_the_entry_point_would_misread():
    model = RobotModel()
    good = np.zeros(50)
    args = (good, good, good, np.zeros(26, dtype=np.int64), *model.computed_views())
    check_arguments(sense_arm, *args)
    with pytest.raises(TypeError):
        check_arguments(sense_arm, good.astype(np.float32), *args[1:])
    with pytest.raises(TypeError):
        check_arguments(sense_arm, *args[:3], np.zeros(26, dtype=np.int32))
    frozen = np.zeros(101)
    frozen.setflags(write=False)
    with pytest.raises(TypeError):  # an output must be writable
        check_arguments(sense_arm, *args, np.zeros(61), np.zeros(0), frozen)
    with pytest.raises(TypeError):  # a buffer must be contiguous
        check_arguments(sense_arm, *args, np.zeros(122)[::2])


@pytest.mark.slow
def test_a_deep_copy_steps_on_its_own_data(bare_scene):
    """The views a cell holds (MjData, Pinocchio) are rebound to the copy's own data."""
    cell = Cell(bare_scene)
    for _ in range(5):
        cell.step()
    fork = copy.deepcopy(cell)
    fork.set_command("leader", ArmCommand(twist=[0.05, 0.0, 0.0, 0.0, 0.0, 0.0]))
    for _ in range(30):
        fork.step()
    for arm in fork._arms.values():
        assert np.shares_memory(arm._q9, fork.data.qpos)
        np.testing.assert_array_equal(arm._pinocchio[0], arm.model.data.M)
    twin = copy.deepcopy(cell)  # the original did not move: a copy of it repeats the fork's run
    twin.set_command("leader", ArmCommand(twist=[0.05, 0.0, 0.0, 0.0, 0.0, 0.0]))
    for _ in range(30):
        state = twin.step()
    np.testing.assert_array_equal(state.leader.q, fork.state().leader.q)
    np.testing.assert_array_equal(state.leader.wrench_estimate, fork.state().leader.wrench_estimate)
    assert cell.state().time_s < fork.state().time_s
