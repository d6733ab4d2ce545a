"""MuJoCo and Pinocchio read the same panda.urdf and must agree on its dynamics."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from core import panda_asset
from core.control.robot_model import ARM_DOF, RobotModel
from core.sim import scene

TOL = 1e-14  # relative to the largest entry compared


def _close(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


@pytest.fixture(scope="module")
def panda():
    model = scene.panda_spec().compile()
    return model, mujoco.MjData(model), RobotModel()


def test_mass_bias_and_jacobian_agree_to_1e14(panda):
    model, data, pin_model = panda
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(model.jnt_range[:, 0], model.jnt_range[:, 1])
        dq = rng.normal(scale=0.5, size=model.nv)
        data.qpos[:], data.qvel[:] = q, dq
        mujoco.mj_forward(model, data)
        M = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, M)
        M_pin, nle_pin = pin_model.full_terms(q, dq)
        assert _close(M, M_pin) < TOL
        assert _close(data.qfrc_bias, nle_pin) < TOL
        for link in (panda_asset.FLANGE_LINK, panda_asset.TCP_LINK):
            jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
            mujoco.mj_jacBody(model, data, jacp, jacr, model.body(link).id)
            assert _close(np.r_[jacp, jacr], pin_model.frame_jacobian_base(q, link)) < TOL


def test_armature_and_damping_are_the_same_in_both_models(panda):
    model, _, pin_model = panda
    np.testing.assert_array_equal(model.dof_armature, pin_model.model.armature)
    np.testing.assert_array_equal(model.dof_damping, pin_model.damping)


def test_board_frame_terms_match_a_mounted_arm():
    board = scene.BoardParams()
    T = board.base_pose("follower")
    spec = mujoco.MjSpec()
    scene.add_arm(spec, "follower", T)
    model = spec.compile()
    data = mujoco.MjData(model)
    arm = scene.arm_handle(model, "follower", T)
    q = np.array([0.1, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7, 0.02, 0.02])
    data.qpos[arm.qpos_adr] = q
    mujoco.mj_forward(model, data)
    dyn = RobotModel(T_board_base=T).compute(q, np.zeros(9))
    flange = model.body(f"follower/{panda_asset.FLANGE_LINK}").id
    np.testing.assert_allclose(dyn.T_board_flange[:3, 3], data.xpos[flange], atol=1e-12)
    np.testing.assert_allclose(
        dyn.T_board_flange[:3, :3], data.xmat[flange].reshape(3, 3), atol=1e-12
    )
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    mujoco.mj_jacBody(model, data, jacp, jacr, flange)
    np.testing.assert_allclose(dyn.J_flange, np.r_[jacp, jacr][:, :ARM_DOF], atol=1e-12)
    np.testing.assert_allclose(dyn.gravity, data.qfrc_bias[arm.dof_adr[:ARM_DOF]], atol=1e-10)
