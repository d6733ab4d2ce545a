"""Pinocchio model of one Panda (``panda.urdf``), giving the controller its M, C qdot, G and J.

The model holds all 9 joints of the URDF (7 arm joints, 2 finger slides) so that it is the
same multibody MuJoCo simulates; the arm controller uses the 7x7 arm block, in which the
fingers ride as rigid bodies at their current opening. Results are expressed in the board
frame through the arm's base placement ``T_board_base``. One :func:`pinocchio.computeAllTerms`
per tick (it also fills G and the joint Jacobians) serves both the impedance law and the
wrench observer; the Python around it is kept to a few array operations, since at 1 kHz for
two arms every microsecond per call is a millisecond per simulated second.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from core import panda_asset
from core.control import kernels
from core.errors import ParameterError

ARM_DOF = 7
PANDA_DOF = 9
_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
# Reflected rotor inertia [kg m^2] and viscous joint friction [N m s/rad] (MuJoCo Menagerie's
# Panda values); the fingers get a light damping that still lets them close at 0.1 m/s.
ARM_ARMATURE = 0.1
ARM_DAMPING = 1.0
FINGER_ARMATURE = 0.0
FINGER_DAMPING = 2.0


def default_armature() -> np.ndarray:
    """Armature of the 9 joints (9,), in [kg m^2] (arm) and [kg] (fingers)."""
    return np.r_[np.full(ARM_DOF, ARM_ARMATURE), np.full(2, FINGER_ARMATURE)]


def default_damping() -> np.ndarray:
    """Viscous damping of the 9 joints (9,), in [N m s/rad] (arm) and [N s/m] (fingers)."""
    return np.r_[np.full(ARM_DOF, ARM_DAMPING), np.full(2, FINGER_DAMPING)]


@dataclass(frozen=True)
class ArmDynamics:
    """Model terms of the 7 arm joints at one state, board frame.

    Jacobians are 6 x 7, rows (linear velocity of the frame origin, angular velocity), both in
    board axes (Pinocchio's LOCAL_WORLD_ALIGNED).

    Attributes:
        M: Joint-space inertia incl. armature, in [kg m^2].  # (7, 7)
        M_fingers: Arm-finger coupling block of the 9-dof mass matrix, in [kg m].  # (7, 2)
        nle: Coriolis/centrifugal plus gravity torque C(q, qd) qd + G(q), in [N m].  # (7,)
        gravity: Gravity torque G(q), in [N m].  # (7,)
        damping_torque: Viscous joint friction torque D qd, in [N m].  # (7,)
        T_board_tcp: Pose of the hand's TCP (``panda_hand_tcp``).  # (4, 4)
        T_board_flange: Pose of the flange (``panda_link8``).  # (4, 4)
        J_tcp: TCP Jacobian.  # (6, 7)
        J_flange: Flange Jacobian.  # (6, 7)
        M_rows: The arm rows ``[M, M_fingers]`` of the 9-dof mass matrix (None: stacked from
            them).  # (7, 9)
    """

    M: np.ndarray
    M_fingers: np.ndarray
    nle: np.ndarray
    gravity: np.ndarray
    damping_torque: np.ndarray
    T_board_tcp: np.ndarray
    T_board_flange: np.ndarray
    J_tcp: np.ndarray
    J_flange: np.ndarray
    M_rows: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.M_rows is None:
            object.__setattr__(self, "M_rows", np.hstack([self.M, self.M_fingers]))

    @classmethod
    def _of(cls, **terms: np.ndarray) -> ArmDynamics:
        """An instance from all ten terms, without the frozen dataclass's per-field setattr.

        :meth:`RobotModel.compute` makes two per control tick; the generated ``__init__`` sets
        each field through ``object.__setattr__``, which costs more than the terms' arithmetic.
        """
        out = object.__new__(cls)
        out.__dict__.update(terms)
        return out


class RobotModel:
    """Rigid-body dynamics of one Panda mounted at ``T_board_base``.

    Args:
        T_board_base: Pose of the arm's base (``panda_link0``) in the board frame.  # (4, 4)
        armature: Armature per joint, as added to MuJoCo's model.  # (9,)
        damping: Viscous joint damping per joint, as in MuJoCo's model.  # (9,)
    """

    def __init__(
        self,
        T_board_base: np.ndarray | None = None,
        armature: np.ndarray | None = None,
        damping: np.ndarray | None = None,
    ) -> None:
        self.model = pin.buildModelFromUrdf(str(panda_asset.panda_urdf_path()))
        if self.model.nv != PANDA_DOF:
            raise ParameterError(f"panda.urdf must have {PANDA_DOF} dofs, got {self.model.nv}")
        self.model.armature[:] = _vector("armature", default_armature() if armature is None
                                         else armature)
        self.damping = _vector("damping", default_damping() if damping is None else damping)
        self.data = self.model.createData()
        T = np.eye(4) if T_board_base is None else np.asarray(T_board_base, dtype=float)
        if T.shape != (4, 4):
            raise ParameterError(f"T_board_base must be 4x4, got shape {T.shape}")
        self.T_board_base = T
        self._R6 = np.kron(np.eye(2), T[:3, :3])
        self.tcp_frame = self.model.getFrameId(panda_asset.TCP_LINK)
        self.flange_frame = self.model.getFrameId(panda_asset.FLANGE_LINK)
        self.frame_joint = self._frame_joint()
        #: Whether compute() must mirror M's upper triangle (the binding left it undone).
        self.mirror_lower = not self._fills_both_triangles()
        lower = self.model.lowerPositionLimit[:ARM_DOF].copy()
        upper = self.model.upperPositionLimit[:ARM_DOF].copy()
        self.arm_limits = np.stack([lower, upper])  # (2, 7) in [rad]
        self.effort_limits = self.model.effortLimit.copy()  # (9,) in [N m] / [N]

    def compute(self, q: np.ndarray, dq: np.ndarray) -> ArmDynamics:
        """All arm terms at joint positions ``q`` (9,) [rad, m] and velocities ``dq`` (9,)."""
        d = self.data
        model = self.model
        pin.computeAllTerms(model, d, q, dq)
        M = np.empty((PANDA_DOF, PANDA_DOF))
        T_tcp, T_flange = np.empty((4, 4)), np.empty((4, 4))
        J_tcp, J_flange = np.empty((6, ARM_DOF)), np.empty((6, ARM_DOF))
        nle, gravity, damping_torque = np.empty(ARM_DOF), np.empty(ARM_DOF), np.empty(ARM_DOF)
        # updateFramePlacement returns data.oMf[frame]; indexing oMf again costs more.
        kernels.arm_terms(
            self.T_board_base, self.damping, d.M, d.nle, d.g, np.asarray(dq, dtype=float),
            pin.updateFramePlacement(model, d, self.tcp_frame).homogeneous,
            pin.getFrameJacobian(model, d, self.tcp_frame, _WORLD_ALIGNED),
            pin.updateFramePlacement(model, d, self.flange_frame).homogeneous,
            pin.getFrameJacobian(model, d, self.flange_frame, _WORLD_ALIGNED),
            self.mirror_lower, M, nle, gravity, damping_torque, T_tcp, T_flange, J_tcp, J_flange,
        )
        return ArmDynamics._of(
            M=M[:ARM_DOF, :ARM_DOF],
            M_fingers=M[:ARM_DOF, ARM_DOF:],
            nle=nle,
            gravity=gravity,
            damping_torque=damping_torque,
            T_board_tcp=T_tcp,
            T_board_flange=T_flange,
            J_tcp=J_tcp,
            J_flange=J_flange,
            M_rows=M[:ARM_DOF],
        )

    def computed_views(self) -> tuple[np.ndarray, ...]:
        """Views of what :func:`pinocchio.computeAllTerms` fills, for the fused sensing kernel.

        ``(M (9, 9), nle (9,), g (9,), J (6, 9), R (3, 3), p (3,))``: the mass matrix, bias and
        gravity terms, the joint Jacobians (world frame) and the placement of the joint that the
        TCP and flange frames ride on (:func:`core.control.tick_kernels.sense_arm` forms the
        frames from it). Pinocchio's data keeps these arrays in place from one call to the next,
        so views taken once stay current (tests/test_control_kernels.py checks it), and a tick
        reads them without one binding call each.
        """
        d = self.data
        joint = self.frame_joint
        return d.M, d.nle, d.g, d.J, d.oMi[joint].rotation, d.oMi[joint].translation

    def frame_placements(self) -> tuple[np.ndarray, np.ndarray]:
        """Poses (4, 4) of the TCP and the flange in the joint they ride on (constants)."""
        frames = self.model.frames
        return (frames[self.tcp_frame].placement.homogeneous.copy(),
                frames[self.flange_frame].placement.homogeneous.copy())

    def _frame_joint(self) -> int:
        """The joint carrying both the TCP and the flange (the Panda's 7th), checked once."""
        joints = {self.model.frames[f].parentJoint for f in (self.tcp_frame, self.flange_frame)}
        if len(joints) != 1:
            raise ParameterError("the TCP and flange frames must ride on the same joint")
        joint = joints.pop()
        supports = [self.model.idx_vs[j] for j in self.model.supports[joint] if j > 0]
        if sorted(supports)[:ARM_DOF] != list(range(ARM_DOF)):
            raise ParameterError("all 7 arm joints must carry the TCP and flange frames")
        return int(joint)

    def _fills_both_triangles(self) -> bool:
        """Whether ``computeAllTerms`` leaves M whole (a binding that mirrors the upper triangle).

        Pinocchio's algorithm fills M's upper triangle; its Python binding (Pinocchio 3 and 4)
        copies it into the lower one. Probed once, with M poisoned by NaN first: only an exact
        mirror passes, and then :meth:`compute` need not copy the triangle itself.
        """
        self.data.M[:] = np.nan
        pin.computeAllTerms(self.model, self.data, pin.neutral(self.model),
                            np.zeros(self.model.nv))
        M = self.data.M
        return bool(np.array_equal(M, M.T))

    def full_terms(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mass matrix and bias C qd + G of all 9 dofs in the base frame (for checks).

        Returns:
            ``(M, nle)`` with shapes (9, 9) and (9,).
        """
        pin.computeAllTerms(self.model, self.data, q, dq)
        M = np.triu(self.data.M)
        return M + np.triu(M, 1).T, self.data.nle.copy()

    def frame_jacobian_base(self, q: np.ndarray, frame: str) -> np.ndarray:
        """Jacobian (6, 9) of ``frame`` over all 9 dofs in the base frame, rows (v, w)."""
        fid = self.model.getFrameId(frame)
        return pin.computeFrameJacobian(
            self.model, self.data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )

    def tcp_pose(self, q: np.ndarray) -> np.ndarray:
        """Board-frame TCP pose (4, 4) for joints ``q`` (fingers at 0 when given 7 values)."""
        pin.framesForwardKinematics(self.model, self.data, self._full(q))
        return self._pose(self.tcp_frame)

    def tcp_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Board-frame TCP Jacobian (6, 7) over the 7 arm joints (kinematics only)."""
        J = pin.computeFrameJacobian(
            self.model, self.data, self._full(q), self.tcp_frame,
            pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
        )
        return self._R6 @ J[:, :ARM_DOF]

    def tcp_pose_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Board-frame TCP pose (4, 4) and Jacobian (6, 7) from one kinematics pass (for IK)."""
        pin.computeJointJacobians(self.model, self.data, self._full(q))
        return self._pose(self.tcp_frame), self._jacobian(self.tcp_frame)

    def _full(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        return q if q.size == PANDA_DOF else np.r_[q, 0.0, 0.0]

    def _pose(self, frame: int) -> np.ndarray:
        # updateFramePlacement returns data.oMf[frame]; indexing oMf again costs more.
        placement = pin.updateFramePlacement(self.model, self.data, frame)
        return self.T_board_base @ placement.homogeneous

    def _jacobian(self, frame: int) -> np.ndarray:
        J = pin.getFrameJacobian(
            self.model, self.data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return self._R6 @ J[:, :ARM_DOF]


def _vector(name: str, values: np.ndarray) -> np.ndarray:
    out = np.asarray(values, dtype=float).reshape(-1)
    if out.size != PANDA_DOF or not np.all(np.isfinite(out)) or np.any(out < 0.0):
        raise ParameterError(f"{name} must be {PANDA_DOF} finite values >= 0, got {values!r}")
    return out
