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

The arithmetic of one tick is one compiled call, :func:`core.control.kernels.impedance_torque`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core import validate
from core.control import kernels
from core.control.robot_model import ARM_DOF, ArmDynamics
from core.errors import ParameterError

#: Regularisation of the operational-space inertia near singular configurations.
_LAMBDA_EPS = 1e-6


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
    kernels.pose_error_into(_c(T), _c(T_target), e)
    return e


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """Axis times angle (3,) of a rotation matrix, robust near 0 and pi."""
    out = np.empty(3)
    kernels.rotation_vector_into(_c(R), out)
    return out


def _c(a: np.ndarray) -> np.ndarray:
    """``a`` as float64 (a no-op for the float arrays of a tick): one kernel signature."""
    return np.asarray(a, dtype=float)


class CartesianImpedance:
    """The impedance law for one arm.

    Args:
        gains: Damping ratio and posture gains.
        q_posture: Joint posture the nullspace term pulls toward, in [rad].  # (7,)
    """

    def __init__(self, gains: ImpedanceGains, q_posture: np.ndarray) -> None:
        self.gains = gains
        self.q_posture = q_posture
        #: What the compiled law reads of the gains (kernels.impedance_torque): nullspace
        #: stiffness and damping, damping ratio, Lambda's regularisation.
        self.gain_vector = np.array([gains.nullspace_stiffness, gains.nullspace_damping,
                                     gains.damping_ratio, _LAMBDA_EPS])
        self._gains = self.gain_vector

    @property
    def q_posture(self) -> np.ndarray:
        """Joint posture (7,) the nullspace term pulls toward, in [rad].

        Set: converted to a float64 array and its shape checked, so the compiled law can take
        it as it is every tick.
        """
        return self._q_posture

    @q_posture.setter
    def q_posture(self, value: np.ndarray) -> None:
        q = np.array(value, dtype=float)
        if q.shape != (ARM_DOF,):
            raise ParameterError(f"q_posture must have {ARM_DOF} values, got {q.shape}")
        self._q_posture = q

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
        tau = np.empty(ARM_DOF)
        e = np.empty(6)
        e_dot = np.empty(6)
        inputs = (dyn.J_tcp, dyn.M, dyn.nle, dyn.damping_torque, dyn.T_board_tcp,
                  target.T_board_tcp, q, dq, self.q_posture, target.twist, target.accel,
                  target.wrench, stiffness, self._gains)
        try:
            ok = kernels.impedance_torque(*inputs, tau, e, e_dot)
        except TypeError:  # not all float64 arrays (lists, tuples, ints): convert, once per call
            ok = kernels.impedance_torque(*map(_c, inputs), tau, e, e_dot)
        if not ok:
            raise np.linalg.LinAlgError("singular mass matrix or operational-space inertia")
        return ImpedanceOutput(tau=tau, error=e, error_rate=e_dot)
