"""Compiled (numba) kernels of the per-tick arithmetic of the impedance law and wrench observer.

At 500 Hz for two arms, the control and sensing code around Pinocchio was ~0.5 ms of Python per
2 ms tick, against ~0.4 ms of physics: dozens of numpy calls of 1-5 us each on 6x7 and 7x7
arrays, where the arithmetic itself is well under a microsecond. Each kernel here does one
tick's formula in one call, as explicit loops (numba's ``@`` on tiny arrays calls BLAS and costs
~3 us a product). The formulas and the order of their operations are those of the numpy code
they replace (:mod:`core.control.impedance`, :mod:`core.control.wrench_estimator`), so results
agree to rounding (tests/test_control_kernels.py). The kernels write into arrays the caller
owns and return False where a factorisation fails, so the caller decides what that means.

Each public kernel is compiled for one signature (:mod:`core.control.jit`) when this module is
imported; the machine code is cached (docs/performance.md, section 13, gives the costs).
"""

from __future__ import annotations

import math

import numpy as np

from core.control.jit import BOOL, F64, IN1, IN2, OUT1, OUT2, helper, kernel
from core.control.spd import solve_into


@kernel(IN2, OUT1)
def rotation_vector_into(R: np.ndarray, out: np.ndarray) -> None:
    """Write the rotation vector (axis times angle, 3) of rotation matrix ``R`` into ``out``.

    Three branches, as the numpy version: near 0 the skew part over 2 (sin(a) ~ a), near pi the
    axis from the symmetric part (sin(a) ~ 0 loses it) with the skew part's sign, else the skew
    part scaled by ``a / (2 sin a)``.
    """
    cos = min(1.0, max(-1.0, (R[0, 0] + R[1, 1] + R[2, 2] - 1.0) / 2.0))
    angle = math.acos(cos)
    ax = R[2, 1] - R[1, 2]
    ay = R[0, 2] - R[2, 0]
    az = R[1, 0] - R[0, 1]
    if angle < 1e-6:
        out[0], out[1], out[2] = ax / 2.0, ay / 2.0, az / 2.0
    elif math.pi - angle < 1e-4:
        k = 0  # the first largest diagonal entry, as np.argmax
        if R[1, 1] > R[k, k]:
            k = 1
        if R[2, 2] > R[k, k]:
            k = 2
        scale = math.sqrt(2.0 * (1.0 + R[k, k]))
        v0 = (R[0, k] + (1.0 if k == 0 else 0.0)) / scale
        v1 = (R[1, k] + (1.0 if k == 1 else 0.0)) / scale
        v2 = (R[2, k] + (1.0 if k == 2 else 0.0)) / scale
        if v0 * ax + v1 * ay + v2 * az < 0.0:
            v0, v1, v2 = -v0, -v1, -v2
        out[0], out[1], out[2] = angle * v0, angle * v1, angle * v2
    else:
        f = angle / (2.0 * math.sin(angle))
        out[0], out[1], out[2] = ax * f, ay * f, az * f


@kernel(IN2, IN2, OUT1)
def pose_error_into(T: np.ndarray, T_target: np.ndarray, out: np.ndarray) -> None:
    """Write the 6-D error ``x - x*`` (6) into ``out``: position difference, rotation vector.

    The rotation part is the rotation vector of ``R R*^T`` (board axes), the impedance law's
    orientation error.
    """
    R = np.empty((3, 3))
    for i in range(3):
        out[i] = T[i, 3] - T_target[i, 3]
        for j in range(3):
            R[i, j] = T[i, 0] * T_target[j, 0] + T[i, 1] * T_target[j, 1] + T[i, 2] * T_target[j, 2]
    rotation_vector_into(R, out[3:])


@helper
def _posture_solve(M, J, tau_posture, X) -> bool:
    """``X`` (7, 7) = M^-1 [J^T | tau_posture]: the law's one solve with the mass matrix."""
    n = M.shape[0]
    rhs = np.empty((n, 7))
    for i in range(n):
        for r in range(6):
            rhs[i, r] = J[r, i]
        rhs[i, 6] = tau_posture[i]
    return solve_into(M, rhs, X)


@helper
def _operational_inertia(J, X, eps, lam) -> bool:
    """``lam`` (6, 6) = (J M^-1 J^T + eps I)^-1, the TCP inertia Lambda, from ``X`` = M^-1 J^T."""
    A = np.empty((6, 6))
    for r in range(6):
        for c in range(6):
            s = 0.0
            for k in range(J.shape[1]):
                s += J[r, k] * X[k, c]
            A[r, c] = s + eps if r == c else s
    return solve_into(A, np.eye(6), lam)


@helper
def _task_torque(J, X, lam, nle, damping_torque, dq, twist, accel, wrench,  # noqa: PLR0917
                 stiffness, zeta, tau_posture, e, e_dot, tau) -> None:
    """The task and nullspace torque of :func:`impedance_torque`, into ``e_dot`` and ``tau``.

    Called once ``X`` = M^-1 [J^T | tau_posture], Lambda and the pose error ``e`` are known.
    """
    n = J.shape[1]
    f = np.empty(6)
    y = np.empty(6)  # J M^-1 tau_posture
    for r in range(6):
        v = 0.0
        w = 0.0
        for k in range(n):
            v += J[r, k] * dq[k]
            w += J[r, k] * X[k, 6]
        e_dot[r] = v - twist[r]
        y[r] = w
    z = np.empty(6)  # Lambda J M^-1 tau_posture
    for r in range(6):
        damping = (2.0 * zeta) * math.sqrt(stiffness[r] * max(lam[r, r], 0.0))
        a = 0.0
        s = 0.0
        for c in range(6):
            a += lam[r, c] * accel[c]
            s += lam[r, c] * y[c]
        f[r] = wrench[r] - stiffness[r] * e[r] - damping * e_dot[r] + a
        z[r] = s
    for i in range(n):
        jf = 0.0
        jz = 0.0
        for r in range(6):
            jf += J[r, i] * f[r]
            jz += J[r, i] * z[r]
        tau[i] = jf + nle[i] + damping_torque[i] + (tau_posture[i] - jz)


@kernel(IN2, IN2, IN1, IN1, IN2, IN2, IN1, IN1, IN1, IN1, IN1, IN1, IN1, IN1, OUT1, OUT1, OUT1)
def impedance_torque(J, M, nle, damping_torque, T, T_target, q, dq,  # noqa: PLR0917
                     q_posture, twist, accel, wrench, stiffness, gains, tau, e, e_dot) -> bool:
    """The Cartesian impedance law of one tick (:class:`core.control.impedance.CartesianImpedance`).

    ``tau = J^T [f_d - K e - D e_dot + Lambda x_ddot*] + nle + D_q qd + tau_null``, with
    ``D = 2 zeta sqrt(K Lambda_ii)`` and ``tau_null`` the posture torque projected into the
    nullspace of the dynamically consistent pseudo-inverse. ``gains`` holds (nullspace
    stiffness, nullspace damping, damping ratio zeta, Lambda regularisation eps). Writes ``tau``
    (7), the pose error ``e`` (6) and its rate ``e_dot`` (6); False if a matrix was singular.
    """
    n = J.shape[1]
    tau_posture = np.empty(n)
    for i in range(n):
        tau_posture[i] = gains[0] * (q_posture[i] - q[i]) - gains[1] * dq[i]
    X = np.empty((n, 7))
    lam = np.empty((6, 6))
    if not _posture_solve(M, J, tau_posture, X) or not _operational_inertia(J, X, gains[3], lam):
        return False
    pose_error_into(T, T_target, e)
    _task_torque(J, X, lam, nle, damping_torque, dq, twist, accel, wrench, stiffness,
                 gains[2], tau_posture, e, e_dot, tau)
    return True


@kernel(IN2, IN1, IN1, IN1, IN1, F64, F64, BOOL, OUT1, OUT1, OUT1, OUT2, OUT1, OUT1)
def momentum_observer_step(M_rows, dq_full, nle, damping_torque, tau,  # noqa: PLR0917
                           gain, dt, started, p0, integral, residual, M_prev, known_prev,
                           dq_prev) -> None:
    """One tick of the generalized-momentum observer (:class:`MomentumObserver`), in place.

    With ``p = M_rows qd`` and ``known = nle + D qd``: on the first tick (``started`` False)
    ``p0 = p``; after it, the integral gains ``(tau - (known + known_prev)/2 + r) dt`` (the
    trapezoid rule) plus ``(M_rows - M_prev) (qd + qd_prev)/2`` (M_dot qd over the tick), and the
    residual becomes ``r = gain (p - p0 - integral)``. ``M_rows`` (7, 9), ``dq_full`` (9) and
    ``known`` are then kept in ``M_prev``, ``dq_prev``, ``known_prev`` for the next tick.
    """
    rows, cols = M_rows.shape
    for i in range(rows):
        p = 0.0
        m_dot_qd = 0.0
        for j in range(cols):
            p += M_rows[i, j] * dq_full[j]
            m_dot_qd += (M_rows[i, j] - M_prev[i, j]) * (0.5 * (dq_full[j] + dq_prev[j]))
        known = nle[i] + damping_torque[i]
        if not started:
            p0[i] = p
        else:
            integral[i] += (tau[i] - 0.5 * (known + known_prev[i]) + residual[i]) * dt
            integral[i] += m_dot_qd
            residual[i] = gain * (p - p0[i] - integral[i])
        known_prev[i] = known
        for j in range(cols):
            M_prev[i, j] = M_rows[i, j]
    for j in range(dq_full.shape[0]):
        dq_prev[j] = dq_full[j]


@kernel(IN2, IN1, F64, OUT1)
def flange_wrench_step(J, tau_ext, alpha, wrench) -> bool:
    """Map the external joint torque to the flange and low-pass it, in place in ``wrench`` (6).

    ``raw = pinv(J^T) tau_ext = (J J^T)^-1 J tau_ext`` for the full-rank 6 x 7 flange Jacobian,
    then ``wrench += alpha (raw - wrench)``. False (``wrench`` untouched) if ``J J^T`` is
    singular.
    """
    n = J.shape[1]
    A = np.empty((6, 6))
    b = np.empty((6, 1))
    for r in range(6):
        for c in range(6):
            s = 0.0
            for k in range(n):
                s += J[r, k] * J[c, k]
            A[r, c] = s
        s = 0.0
        for k in range(n):
            s += J[r, k] * tau_ext[k]
        b[r, 0] = s
    raw = np.empty((6, 1))
    if not solve_into(A, b, raw):
        return False
    for r in range(6):
        wrench[r] += alpha * (raw[r, 0] - wrench[r])
    return True


@kernel(IN2, IN2, IN2, OUT2, OUT2)
def board_frame_terms(T_base, H, J_local, T_out, J_out) -> None:
    """Express one frame's pose and Jacobian in the board frame, in place.

    ``T_out`` (4, 4) = ``T_base H`` (the frame's placement in the base) and ``J_out`` (6, 7) =
    ``blockdiag(R, R) J_local[:, :7]`` with ``R`` the base's rotation (both Jacobian halves,
    linear and angular, rotate alike). ``J_local`` (6, 9) is Pinocchio's world-aligned Jacobian.
    """
    for i in range(4):
        for j in range(4):
            T_out[i, j] = (T_base[i, 0] * H[0, j] + T_base[i, 1] * H[1, j]
                           + T_base[i, 2] * H[2, j] + T_base[i, 3] * H[3, j])
    for half in range(0, 6, 3):
        for i in range(3):
            for c in range(J_out.shape[1]):
                J_out[half + i, c] = (T_base[i, 0] * J_local[half, c]
                                      + T_base[i, 1] * J_local[half + 1, c]
                                      + T_base[i, 2] * J_local[half + 2, c])


@kernel(IN2, IN1, IN2, IN1, IN1, IN1, IN2, IN2, IN2, IN2, BOOL,
        OUT2, OUT1, OUT1, OUT1, OUT2, OUT2, OUT2, OUT2)
def arm_terms(T_base, damping, M_src, nle_src, g_src, dq, H_tcp, J_tcp_local,  # noqa: PLR0917
              H_flange, J_flange_local, mirror, M, nle, gravity, damping_torque, T_tcp, T_flange,
              J_tcp, J_flange) -> None:
    """One tick's Pinocchio terms into fresh arrays, board frame (:meth:`RobotModel.compute`).

    Writes ``M`` (9, 9) from ``M_src`` (its upper triangle mirrored into the lower when
    ``mirror``), the first 7 entries of ``nle_src`` and ``g_src`` into ``nle`` and ``gravity``,
    ``damping[:7] * dq[:7]`` into ``damping_torque``, and both frames' poses (4, 4) and
    Jacobians (6, 7) through :func:`board_frame_terms`. The caller allocates the outputs (cheaper
    than returning new arrays from compiled code) and freezes them in its snapshot.
    """
    n = M_src.shape[0]
    for i in range(n):
        for j in range(n):
            M[i, j] = M_src[j, i] if mirror and i > j else M_src[i, j]
    for i in range(nle.shape[0]):
        nle[i] = nle_src[i]
        gravity[i] = g_src[i]
        damping_torque[i] = damping[i] * dq[i]
    board_frame_terms(T_base, H_tcp, J_tcp_local, T_tcp, J_tcp)
    board_frame_terms(T_base, H_flange, J_flange_local, T_flange, J_flange)
