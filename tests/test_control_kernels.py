"""The compiled per-tick kernels against the numpy formulas they replace, to rounding."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg import lapack

from core.control import kernels
from core.control.impedance import (
    CartesianImpedance,
    ImpedanceGains,
    ImpedanceTarget,
    pose_error,
    rotation_vector,
)
from core.control.robot_model import ARM_DOF, ArmDynamics, RobotModel
from core.control.spd import lu_solve, spd_inverse, spd_solve
from core.control.wrench_estimator import EstimatorParams, WrenchEstimator

RTOL = 1e-10
SEEDS = range(8)


# ---- the numpy reference formulas (the code before the kernels) ----

def _ref_solve(A, B):
    _, x, info = lapack.dposv(A, B)
    return np.linalg.solve(A, B) if info != 0 else x


def _ref_rotation_vector(R):
    cos = min(1.0, max(-1.0, (float(R[0, 0] + R[1, 1] + R[2, 2]) - 1.0) / 2.0))
    angle = math.acos(cos)
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-6:
        return axis / 2.0
    if math.pi - angle < 1e-4:
        k = int(np.argmax(np.diag(R)))
        v = (R[:, k] + np.eye(3)[k]) / np.sqrt(2.0 * (1.0 + R[k, k]))
        return angle * (v if v @ axis >= 0.0 else -v)
    return axis * (angle / (2.0 * math.sin(angle)))


def _ref_pose_error(T, T_target):
    return np.r_[T[:3, 3] - T_target[:3, 3], _ref_rotation_vector(T[:3, :3] @ T_target[:3, :3].T)]


def _ref_torque(gains, q_posture, dyn, q, dq, *, target, stiffness):
    J = dyn.J_tcp
    tau_posture = gains.nullspace_stiffness * (q_posture - q) - gains.nullspace_damping * dq
    X = _ref_solve(dyn.M, np.column_stack([J.T, tau_posture]))
    lam = _ref_solve(J @ X[:, :6] + 1e-6 * np.eye(6), np.eye(6))
    e = _ref_pose_error(dyn.T_board_tcp, target.T_board_tcp)
    e_dot = J @ dq - target.twist
    damping = (2.0 * gains.damping_ratio) * np.sqrt(stiffness * np.maximum(lam.diagonal(), 0.0))
    f = target.wrench - stiffness * e - damping * e_dot + lam @ target.accel
    tau_null = tau_posture - J.T @ (lam @ (J @ X[:, 6]))
    return J.T @ f + dyn.nle + dyn.damping_torque + tau_null, e, e_dot


class _RefObserver:
    def __init__(self, gain):
        self.gain, self.integral, self.p0, self.last = gain, np.zeros(ARM_DOF), None, None
        self.residual = np.zeros(ARM_DOF)

    def update(self, dyn, dq_full, tau, dt):
        p = dyn.M_rows @ dq_full
        known = dyn.nle + dyn.damping_torque
        if self.last is None:
            self.p0 = p
        else:
            M_prev, known_prev, dq_prev = self.last
            m_dot_qd = (dyn.M_rows - M_prev) @ (0.5 * (dq_full + dq_prev))
            self.integral += (tau - 0.5 * (known + known_prev) + self.residual) * dt
            self.integral += m_dot_qd
            self.residual = self.gain * (p - self.p0 - self.integral)
        self.last = (dyn.M_rows, known, dq_full)
        return self.residual.copy()


# ---- random well-conditioned inputs ----

def _spd(rng, n):
    B = rng.normal(size=(n, n))
    return B @ B.T + n * np.eye(n)


def _rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def _pose(rng, angle=None):
    T = np.eye(4)
    T[:3, :3] = _rotation(rng.normal(size=3), rng.uniform(0, 3) if angle is None else angle)
    T[:3, 3] = rng.normal(size=3)
    return T


def _dynamics(rng):
    M9 = _spd(rng, 9)
    return ArmDynamics(
        M=M9[:7, :7], M_fingers=M9[:7, 7:], nle=rng.normal(size=7), gravity=rng.normal(size=7),
        damping_torque=rng.normal(size=7), T_board_tcp=_pose(rng), T_board_flange=_pose(rng),
        J_tcp=rng.normal(size=(6, 7)), J_flange=rng.normal(size=(6, 7)), M_rows=M9[:7],
    )


# ---- the tests ----

@pytest.mark.parametrize("angle", [0.0, 1e-9, 5e-7, 0.3, 2.0, 3.0, math.pi - 5e-5,
                                   math.pi - 1e-8, math.pi])
@pytest.mark.parametrize("seed", range(4))
def test_rotation_vector_matches_numpy_in_every_branch(angle, seed):
    R = _rotation(np.random.default_rng(seed).normal(size=3), angle)
    np.testing.assert_allclose(rotation_vector(R), _ref_rotation_vector(R), rtol=RTOL,
                               atol=1e-15)


@pytest.mark.parametrize("seed", SEEDS)
def test_pose_error_matches_numpy(seed):
    rng = np.random.default_rng(seed)
    T, T_target = _pose(rng), _pose(rng)
    np.testing.assert_allclose(pose_error(T, T_target), _ref_pose_error(T, T_target), rtol=RTOL)


@pytest.mark.parametrize("seed", SEEDS)
def test_spd_solve_and_inverse_match_lapack(seed):
    rng = np.random.default_rng(seed)
    A, B = _spd(rng, 7), rng.normal(size=(7, 3))
    np.testing.assert_allclose(spd_solve(A, B), _ref_solve(A, B), rtol=RTOL)
    np.testing.assert_allclose(spd_solve(A, B[:, 0]), _ref_solve(A, B[:, 0]), rtol=RTOL)
    np.testing.assert_allclose(spd_inverse(A), np.linalg.inv(A), rtol=RTOL, atol=1e-14)


@pytest.mark.parametrize("seed", SEEDS)
def test_not_positive_definite_falls_back_to_lu(seed):
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    A = Q @ np.diag([3.0, -2.0, 1.0, 4.0, -1.5, 2.5]) @ Q.T  # symmetric indefinite
    B = rng.normal(size=(6, 2))
    np.testing.assert_allclose(spd_solve(A, B), np.linalg.solve(A, B), rtol=RTOL)
    G = rng.normal(size=(5, 5))  # general, not symmetric
    X = np.empty((5, 2))
    assert lu_solve(G, B[:5], X)
    np.testing.assert_allclose(X, np.linalg.solve(G, B[:5]), rtol=RTOL)


def test_singular_matrix_raises_like_numpy():
    with pytest.raises(np.linalg.LinAlgError):
        spd_solve(np.zeros((6, 6)), np.ones(6))


@pytest.mark.parametrize("seed", SEEDS)
def test_impedance_torque_matches_numpy(seed):
    rng = np.random.default_rng(seed)
    gains = ImpedanceGains(damping_ratio=0.8, nullspace_stiffness=12.0, nullspace_damping=1.5)
    q_posture = rng.normal(size=7)
    dyn = _dynamics(rng)
    q, dq = rng.normal(size=7), rng.normal(size=7)
    target = ImpedanceTarget(_pose(rng), rng.normal(size=6), rng.normal(size=6),
                             rng.normal(size=6))
    stiffness = rng.uniform(10.0, 2000.0, size=6)
    out = CartesianImpedance(gains, q_posture).torque(dyn, q, dq, target, stiffness)
    tau, e, e_dot = _ref_torque(gains, q_posture, dyn, q, dq, target=target, stiffness=stiffness)
    np.testing.assert_allclose(out.tau, tau, rtol=RTOL, atol=1e-12 * np.abs(tau).max())
    np.testing.assert_allclose(out.error, e, rtol=RTOL)
    np.testing.assert_allclose(out.error_rate, e_dot, rtol=RTOL)


@pytest.mark.parametrize("seed", SEEDS)
def test_observer_and_flange_wrench_match_numpy(seed):
    rng = np.random.default_rng(seed)
    dt, cutoff = 0.002, 30.0
    est = WrenchEstimator(EstimatorParams(observer_gain=80.0, cutoff_hz=cutoff), dt)
    ref, ref_wrench = _RefObserver(80.0), np.zeros(6)
    alpha = 1.0 - math.exp(-2.0 * math.pi * cutoff * dt)
    dyn = _dynamics(rng)
    for _ in range(20):
        # A slowly changing state, as from tick to tick.
        M9 = np.block([[dyn.M, dyn.M_fingers], [dyn.M_fingers.T, np.eye(2)]])
        M9 = M9 + 0.01 * _spd(rng, 9) / 9
        dyn = ArmDynamics(M=M9[:7, :7], M_fingers=M9[:7, 7:], nle=dyn.nle + rng.normal(size=7),
                          gravity=dyn.gravity, damping_torque=rng.normal(size=7),
                          T_board_tcp=dyn.T_board_tcp, T_board_flange=dyn.T_board_flange,
                          J_tcp=dyn.J_tcp, J_flange=dyn.J_flange + 0.01 * rng.normal(size=(6, 7)))
        dq_full, tau = rng.normal(size=9), rng.normal(size=7)
        wrench = est.update(dyn, dq_full, tau)
        r = ref.update(dyn, dq_full.copy(), tau, dt)
        J = dyn.J_flange
        ref_wrench += alpha * (_ref_solve(J @ J.T, J @ r) - ref_wrench)
        np.testing.assert_allclose(est.observer.residual, r, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(wrench, ref_wrench, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_arm_terms_match_numpy(seed):
    rng = np.random.default_rng(seed)
    T_base = _pose(rng)
    model = RobotModel(T_board_base=T_base)
    q = np.r_[rng.uniform(-1.0, 1.0, size=7), 0.02, 0.02]
    dq = rng.normal(size=9)
    dyn = model.compute(q, dq)
    pin.computeAllTerms(model.model, model.data, q, dq)
    M = np.triu(model.data.M) + np.triu(model.data.M, 1).T
    R6 = np.kron(np.eye(2), T_base[:3, :3])
    frames = ((model.tcp_frame, dyn.T_board_tcp, dyn.J_tcp),
              (model.flange_frame, dyn.T_board_flange, dyn.J_flange))
    for frame, T, J in frames:
        H = pin.updateFramePlacement(model.model, model.data, frame).homogeneous
        J_local = pin.getFrameJacobian(model.model, model.data, frame,
                                       pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(T, T_base @ H, rtol=RTOL, atol=1e-15)
        np.testing.assert_allclose(J, R6 @ J_local[:, :7], rtol=RTOL, atol=1e-15)
    np.testing.assert_array_equal(dyn.M_rows, M[:7])
    np.testing.assert_array_equal(dyn.M, M[:7, :7])
    np.testing.assert_array_equal(dyn.nle, model.data.nle[:7])
    np.testing.assert_array_equal(dyn.gravity, model.data.g[:7])
    np.testing.assert_array_equal(dyn.damping_torque, model.damping[:7] * dq[:7])


def test_arm_terms_mirror_the_upper_triangle():
    M_src = np.triu(np.arange(81.0).reshape(9, 9))
    z9, H, J = np.zeros(9), np.eye(4), np.zeros((6, 9))
    M, T, Jb, v = np.empty((9, 9)), np.empty((4, 4)), np.empty((6, 7)), np.empty(7)
    kernels.arm_terms(np.eye(4), z9, M_src, z9, z9, z9, H, J, H, J, True, M, v, v, v, T, T, Jb, Jb)
    np.testing.assert_array_equal(M, np.triu(M_src) + np.triu(M_src, 1).T)


def test_state_check_matches_the_numpy_test():
    from core.sim.divergence import STATE_NAN, STATE_OK, STATE_TOO_FAST, state_check

    def ref(qpos, qvel, bound):
        speed_ok = np.all(np.abs(qvel) <= bound)
        if not speed_ok and not np.all(np.isfinite(qvel)) or not np.all(np.isfinite(qpos)):
            return STATE_NAN
        return STATE_OK if speed_ok else STATE_TOO_FAST

    bound = np.r_[np.full(5, 10.0), np.inf]
    cases = [np.zeros(6), np.r_[0.0, 11.0, 0, 0, 0, 0], np.r_[0.0, np.nan, 0, 0, 0, 0],
             np.r_[20.0, 0, 0, -np.inf, 0, 0], np.r_[0.0, 0, 0, 0, 0, np.inf]]
    for qvel in cases:
        for qpos in (np.zeros(4), np.r_[0.0, np.nan, 0.0, 0.0]):
            assert state_check(qpos, qvel, bound) == ref(qpos, qvel, bound)
