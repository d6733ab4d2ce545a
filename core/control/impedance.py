"""Cartesian impedance control of one arm's TCP, the paper's law with 6-D pose error.

The paper (Clip Fixing Skill) writes

    tau_u = J^T [ -f^d - K_c(t) e - D_c e_dot + M_c x_ddot^d + C_c x_dot^d + G_c ].

Sign conventions here: the pose error is ``e = x - x*`` (actual minus target: the sign that
makes ``-K e`` a restoring force; the paper's ``e = x* - x`` would push away), and ``f_d`` is the
wrench the robot applies *to its environment*, so the commanded TCP wrench is ``+f_d``:

    tau = J^T [ f_d - K e - D e_dot + Lambda x_ddot* ] + C(q, qd) qd + G(q) + D_q qd + tau_null.

``J^T (C_c x_dot + G_c)`` is applied as the joint-space ``C qd + G`` (Pinocchio's ``nle``), exact
for the redundant Panda, whose ``J^T G_c`` would drop gravity's nullspace part; the viscous
joint friction ``D_q qd`` of the model is compensated too. The orientation error is the rotation
vector of ``R R*^T`` in board axes. ``tau_null`` pulls the elbow toward a posture inside the
nullspace of the dynamically consistent pseudo-inverse, so it does not disturb the TCP.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core import validate
from core.control.robot_model import ARM_DOF, ArmDynamics
from core.control.spd import spd_inverse, spd_solve
from core.errors import ParameterError

#: Regularisation of the operational-space inertia near singular configurations.
_LAMBDA_EPS = 1e-6
_EPS_I6 = _LAMBDA_EPS * np.eye(6)
_EPS_I6.setflags(write=False)


@dataclass(frozen=True)
class ImpedanceGains:
    """Gains of the Cartesian impedance law besides the stiffness K.

    Attributes:
        damping_ratio: zeta of ``D = 2 zeta sqrt(K Lambda_ii)`` per TCP axis.
        nullspace_stiffness: Joint stiffness of the posture term, in [N m/rad].
        nullspace_damping: Joint damping of the posture term, in [N m s/rad].
    """

    damping_ratio: float = 1.0
    nullspace_stiffness: float = 10.0
    nullspace_damping: float = 2.0

    def __post_init__(self) -> None:
        validate.positive("damping_ratio", self.damping_ratio)
        validate.non_negative("nullspace_stiffness", self.nullspace_stiffness)
        validate.non_negative("nullspace_damping", self.nullspace_damping)


@dataclass(frozen=True)
class ImpedanceTarget:
    """Desired TCP motion and force for one control tick, all in the board frame.

    Attributes:
        T_board_tcp: Target pose x*.  # (4, 4)
        twist: Target velocity x_dot* (v [m/s], w [rad/s]).  # (6,)
        accel: Target acceleration x_ddot* ([m/s^2], [rad/s^2]).  # (6,)
        wrench: Feed-forward wrench f_d applied to the environment ([N], [N m]).  # (6,)
    """

    T_board_tcp: np.ndarray
    twist: np.ndarray
    accel: np.ndarray
    wrench: np.ndarray


@dataclass(frozen=True)
class ImpedanceOutput:
    """Torque and errors of one control tick.

    Attributes:
        tau: Joint torque command, in [N m].  # (7,)
        error: Pose error e = x - x* (position [m], rotation vector [rad]).  # (6,)
        error_rate: Twist error e_dot = x_dot - x_dot* ([m/s], [rad/s]).  # (6,)
    """

    tau: np.ndarray
    error: np.ndarray
    error_rate: np.ndarray


def pose_error(T: np.ndarray, T_target: np.ndarray) -> np.ndarray:
    """6-D error ``x - x*``: position difference and rotation vector of ``R R*^T`` (6,)."""
    e = np.empty(6)
    e[:3] = T[:3, 3] - T_target[:3, 3]
    e[3:] = rotation_vector(T[:3, :3] @ T_target[:3, :3].T)
    return e


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """Axis times angle (3,) of a rotation matrix, robust near 0 and pi."""
    cos = min(1.0, max(-1.0, (float(R[0, 0] + R[1, 1] + R[2, 2]) - 1.0) / 2.0))
    angle = math.acos(cos)
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-6:
        return axis / 2.0
    if math.pi - angle < 1e-4:
        # sin(angle) ~ 0: take the axis from the symmetric part, sign from the skew part.
        k = int(np.argmax(np.diag(R)))
        v = (R[:, k] + np.eye(3)[k]) / np.sqrt(2.0 * (1.0 + R[k, k]))
        return angle * (v if v @ axis >= 0.0 else -v)
    return axis * (angle / (2.0 * math.sin(angle)))


class CartesianImpedance:
    """The impedance law for one arm.

    Args:
        gains: Damping ratio and posture gains.
        q_posture: Joint posture the nullspace term pulls toward, in [rad].  # (7,)
    """

    def __init__(self, gains: ImpedanceGains, q_posture: np.ndarray) -> None:
        self.gains = gains
        q_posture = np.asarray(q_posture, dtype=float)
        if q_posture.shape != (ARM_DOF,):
            raise ParameterError(f"q_posture must have {ARM_DOF} values, got {q_posture.shape}")
        self.q_posture = q_posture

    def torque(
        self,
        dyn: ArmDynamics,
        q: np.ndarray,
        dq: np.ndarray,
        target: ImpedanceTarget,
        stiffness: np.ndarray,
    ) -> ImpedanceOutput:
        """Joint torques for arm joints ``q``, ``dq`` (7,) under TCP ``stiffness`` K (6,).

        Args:
            dyn: Model terms at the current state.
            q: Arm joint positions, in [rad].  # (7,)
            dq: Arm joint velocities, in [rad/s].  # (7,)
            target: Desired pose, twist, acceleration and applied wrench.
            stiffness: Diagonal of K ([N/m] x3, [N m/rad] x3).  # (6,)

        Returns:
            The torque and the tracking errors.
        """
        J = dyn.J_tcp
        g = self.gains
        tau_posture = g.nullspace_stiffness * (self.q_posture - q) - g.nullspace_damping * dq
        # One Cholesky solve gives M^-1 J^T (7, 6) and M^-1 tau_posture (7,).
        rhs = np.empty((ARM_DOF, 7))
        rhs[:, :6] = J.T
        rhs[:, 6] = tau_posture
        X = spd_solve(dyn.M, rhs)
        lam = spd_inverse(J @ X[:, :6] + _EPS_I6)
        e = pose_error(dyn.T_board_tcp, target.T_board_tcp)
        e_dot = J @ dq - target.twist
        inertia = np.maximum(lam.diagonal(), 0.0)
        damping = (2.0 * g.damping_ratio) * np.sqrt(stiffness * inertia)
        f = target.wrench - stiffness * e - damping * e_dot + lam @ target.accel
        # The nullspace projector of the dynamically consistent pseudo-inverse
        # J# = M^-1 J^T Lambda, I - J^T Lambda J M^-1, applied to tau_posture.
        tau_null = tau_posture - J.T @ (lam @ (J @ X[:, 6]))
        tau = J.T @ f + dyn.nle + dyn.damping_torque + tau_null
        return ImpedanceOutput(tau=tau, error=e, error_rate=e_dot)
