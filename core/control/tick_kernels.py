"""The control tick of one arm as two compiled calls: the impedance law, then the sensing.

:meth:`core.sim.cell.Cell.step` ran, per arm and tick, the impedance law, four Pinocchio
accessors, the board-frame terms, the observer and the flange wrench as separate kernels with
their arrays and result objects made in Python (~20 small arrays, ~15 calls). After
``mj_step`` the caches are cold, and each of those Python steps cost several times its hot
cost. Here each phase is one call on a few flat buffers (:mod:`core.control.tick_layout`):

- :func:`control_arm` reads the joint state from MjData's own arrays, runs
  :func:`core.control.kernels.impedance_torque` on the last tick's terms, writes the torques
  into ``ctrl`` and the target and stiffness into the tick's snapshot buffer;
- :func:`sense_arm` reads what one ``pinocchio.computeAllTerms`` left in Pinocchio's data (M,
  nle, G, the joint Jacobians and the placement of the joint both frames ride on, arrays held
  once as views), forms the TCP and flange poses and Jacobians as
  ``updateFramePlacement``/``getFrameJacobian`` do, expresses them in the board frame, and
  runs the momentum observer and flange wrench of :mod:`core.control.wrench_estimator`.

The formulas call the kernels of :mod:`core.control.kernels` (or repeat Pinocchio's
operations in its order), so the results are those of the separate calls.
"""

from __future__ import annotations

import numpy as np
from numba import types

from core.control import kernels
from core.control.jit import IN1, IN2, OUT1, kernel
from core.control.tick_layout import (
    C_ALPHA,
    C_DAMPING,
    C_DT,
    C_GAIN,
    C_H_FLANGE,
    C_H_TCP,
    C_MIRROR,
    C_T_BASE,
    D_DAMPING,
    D_GRAVITY,
    D_J_FLANGE,
    D_J_TCP,
    D_M,
    D_NLE,
    E_ERROR,
    E_RATE,
    E_WIDTH,
    E_WIDTH_RATE,
    I_ACT,
    I_DOF,
    I_QPOS,
    O_DQ_PREV,
    O_INTEGRAL,
    O_KNOWN_PREV,
    O_M_PREV,
    O_P0,
    O_RESIDUAL,
    O_STARTED,
    S_DQ,
    S_Q,
    S_STIFFNESS,
    S_T_FLANGE,
    S_T_TARGET,
    S_T_TCP,
    S_TAU,
    S_WRENCH_ESTIMATE,
    S_WRENCH_TRUE,
)

#: The arm's MjData addresses: a read-only int64 array.
INDEX = types.Array(types.int64, 1, "A", readonly=True)
#: The flat buffers of :mod:`core.control.tick_layout`: contiguous (their fields are reshaped
#: views), writable or read-only.
BUF = types.Array(types.float64, 1, "C")
BUF_IN = types.Array(types.float64, 1, "C", readonly=True)

_ARM = 7
_PANDA = 9


@kernel(IN1, IN1, INDEX, BUF_IN, BUF_IN, IN2, IN1, IN1, IN1, IN1, IN1, IN1, OUT1, OUT1, BUF)
def control_arm(qpos, qvel, index, snapshot_prev, dynamics, target, twist,  # noqa: PLR0917
                accel, wrench, stiffness, q_posture, gains, ctrl, errors, snapshot) -> bool:
    """One tick of the impedance law for one arm; False if a matrix was singular.

    ``snapshot_prev`` and ``dynamics`` are the last tick's buffers (its TCP pose and model
    terms), ``target`` (4, 4) the target pose x*, ``gains`` as
    :func:`core.control.kernels.impedance_torque`. Writes the 7 torques into ``ctrl`` at the
    arm's actuators, e, e_dot and the finger opening and its rate into ``errors``, and the
    target and ``stiffness`` into the new tick's ``snapshot``.
    """
    q = np.empty(_ARM)
    dq = np.empty(_ARM)
    for i in range(_ARM):
        q[i] = qpos[index[I_QPOS + i]]
        dq[i] = qvel[index[I_DOF + i]]
    M = dynamics[D_M:D_M + _PANDA * _PANDA].reshape((_PANDA, _PANDA))
    J = dynamics[D_J_TCP:D_J_TCP + 6 * _ARM].reshape((6, _ARM))
    T = snapshot_prev[S_T_TCP:S_T_TCP + 16].reshape((4, 4))
    tau = np.empty(_ARM)
    ok = kernels.impedance_torque(
        J, M[:_ARM, :_ARM], dynamics[D_NLE:D_NLE + _ARM], dynamics[D_DAMPING:D_DAMPING + _ARM],
        T, target, q, dq, q_posture, twist, accel, wrench, stiffness, gains, tau,
        errors[E_ERROR:E_ERROR + 6], errors[E_RATE:E_RATE + 6],
    )
    if not ok:
        return False
    for i in range(_ARM):
        ctrl[index[I_ACT + i]] = tau[i]
    errors[E_WIDTH] = qpos[index[I_QPOS + _ARM]] + qpos[index[I_QPOS + _ARM + 1]]
    errors[E_WIDTH_RATE] = qvel[index[I_DOF + _ARM]] + qvel[index[I_DOF + _ARM + 1]]
    for i in range(4):
        for j in range(4):
            snapshot[S_T_TARGET + 4 * i + j] = target[i, j]
    for k in range(6):
        snapshot[S_STIFFNESS + k] = stiffness[k]
    return True


@kernel(IN2, IN1, IN1, IN2, OUT1, OUT1)
def frame_in_joint(R_joint, p_joint, placement, J_world, H, J_local) -> None:  # noqa: PLR0917
    """A frame's placement ``H`` (16,) and LOCAL_WORLD_ALIGNED Jacobian ``J_local`` (6 x 9 flat).

    As Pinocchio's ``updateFramePlacement`` (``oMf = oMi[parent] * placement``, rotation
    ``R_joint R_p``, origin ``R_joint p_p + p_joint``) and ``getFrameJacobian`` (each column
    of the joint Jacobians ``J_world``, its linear part less ``p x w``, for the arm joints, which
    all support both frames). ``placement`` (16,) is the frame's pose in its parent joint.
    """
    for i in range(3):
        for j in range(3):
            H[4 * i + j] = (R_joint[i, 0] * placement[j] + R_joint[i, 1] * placement[4 + j]
                            + R_joint[i, 2] * placement[8 + j])
        H[4 * i + 3] = (R_joint[i, 0] * placement[3] + R_joint[i, 1] * placement[7]
                        + R_joint[i, 2] * placement[11]) + p_joint[i]
    H[12], H[13], H[14], H[15] = 0.0, 0.0, 0.0, 1.0
    p0, p1, p2 = H[3], H[7], H[11]
    n = J_world.shape[1]
    for c in range(n):
        w0, w1, w2 = J_world[3, c], J_world[4, c], J_world[5, c]
        J_local[c] = J_world[0, c] - (p1 * w2 - p2 * w1)
        J_local[n + c] = J_world[1, c] - (p2 * w0 - p0 * w2)
        J_local[2 * n + c] = J_world[2, c] - (p0 * w1 - p1 * w0)
        J_local[3 * n + c] = w0
        J_local[4 * n + c] = w1
        J_local[5 * n + c] = w2


@kernel(BUF, OUT1, BUF, BUF_IN, IN1, OUT1, IN1, BUF_IN)
def _observe(observer, wrench, snapshot, dynamics, dq_full, tau, noise,  # noqa: PLR0917
             constants) -> bool:
    """The observer and flange-wrench step of :func:`sense_arm` on its buffers."""
    if noise.shape[0]:
        for i in range(_ARM):
            tau[i] = tau[i] + noise[i]
    M = dynamics[D_M:D_M + _PANDA * _PANDA].reshape((_PANDA, _PANDA))
    residual = observer[O_RESIDUAL:O_RESIDUAL + _ARM]
    kernels.momentum_observer_step(
        M[:_ARM], dq_full, dynamics[D_NLE:D_NLE + _ARM], dynamics[D_DAMPING:D_DAMPING + _ARM],
        tau, constants[C_GAIN], constants[C_DT], observer[O_STARTED] != 0.0,
        observer[O_P0:O_P0 + _ARM], observer[O_INTEGRAL:O_INTEGRAL + _ARM], residual,
        observer[O_M_PREV:O_M_PREV + _ARM * _PANDA].reshape((_ARM, _PANDA)),
        observer[O_KNOWN_PREV:O_KNOWN_PREV + _ARM], observer[O_DQ_PREV:O_DQ_PREV + _PANDA],
    )
    observer[O_STARTED] = 1.0
    J = dynamics[D_J_FLANGE:D_J_FLANGE + 6 * _ARM].reshape((6, _ARM))
    if not kernels.flange_wrench_step(J, residual, constants[C_ALPHA], wrench):
        return False
    for k in range(6):
        snapshot[S_WRENCH_ESTIMATE + k] = wrench[k]
    return True


@kernel(IN1, IN1, IN1, INDEX, IN2, IN1, IN1, IN2, IN2, IN1, BUF_IN, IN1, BUF, OUT1, BUF, BUF)
def sense_arm(qpos, qvel, actuator_force, index, M_src, nle_src, g_src,  # noqa: PLR0917
              J_world, R_joint, p_joint, constants, noise, observer, wrench, snapshot,
              dynamics) -> bool:
    """The sensing of one arm after the physics; False if the flange Jacobian was singular.

    Pinocchio's ``computeAllTerms`` has run at the new state. Writes the model terms into
    ``dynamics`` (as :func:`core.control.kernels.arm_terms`), the joint state, the applied
    torques, both frames' poses and the observer's wrench into ``snapshot`` (its true wrench
    zeroed: the cell adds contacts), and advances ``observer`` and the filtered ``wrench``
    (:class:`core.control.wrench_estimator.WrenchEstimator`); ``noise`` (7,) is the torque
    sensor's noise, added to the measured torques (an empty array: no noise).
    """
    tau = np.empty(_ARM)
    dq_full = np.empty(_PANDA)
    for i in range(_PANDA):
        dq_full[i] = qvel[index[I_DOF + i]]
    for i in range(_ARM):
        snapshot[S_Q + i] = qpos[index[I_QPOS + i]]
        snapshot[S_DQ + i] = dq_full[i]
        tau[i] = actuator_force[index[I_ACT + i]]
        snapshot[S_TAU + i] = tau[i]
    for k in range(6):
        snapshot[S_WRENCH_TRUE + k] = 0.0
    H = np.empty((2, 16))
    J_local = np.empty((2, 6 * _PANDA))
    frame_in_joint(R_joint, p_joint, constants[C_H_TCP:C_H_TCP + 16], J_world, H[0], J_local[0])
    frame_in_joint(R_joint, p_joint, constants[C_H_FLANGE:C_H_FLANGE + 16], J_world, H[1],
                   J_local[1])
    M = dynamics[D_M:D_M + _PANDA * _PANDA].reshape((_PANDA, _PANDA))
    kernels.arm_terms(
        constants[C_T_BASE:C_T_BASE + 16].reshape((4, 4)), constants[C_DAMPING:C_DAMPING + _PANDA],
        M_src, nle_src, g_src, dq_full, H[0].reshape((4, 4)),
        J_local[0].reshape((6, _PANDA)), H[1].reshape((4, 4)), J_local[1].reshape((6, _PANDA)),
        constants[C_MIRROR] != 0.0, M, dynamics[D_NLE:D_NLE + _ARM],
        dynamics[D_GRAVITY:D_GRAVITY + _ARM], dynamics[D_DAMPING:D_DAMPING + _ARM],
        snapshot[S_T_TCP:S_T_TCP + 16].reshape((4, 4)),
        snapshot[S_T_FLANGE:S_T_FLANGE + 16].reshape((4, 4)),
        dynamics[D_J_TCP:D_J_TCP + 6 * _ARM].reshape((6, _ARM)),
        dynamics[D_J_FLANGE:D_J_FLANGE + 6 * _ARM].reshape((6, _ARM)),
    )
    return _observe(observer, wrench, snapshot, dynamics, dq_full, tau, noise, constants)
