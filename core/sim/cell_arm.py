"""One arm of the work cell: its controller state and its two compiled calls per tick.

Private to :class:`core.sim.cell.Cell`. A tick of one arm is :meth:`CellArm.control` (the
impedance law, the stiffness, the gripper) before the physics and :meth:`CellArm.sense`
(Pinocchio's terms, the wrench observer) after it. Each writes one fresh flat buffer through
one kernel of :mod:`core.control.tick_kernels` (layout in :mod:`core.control.tick_layout`):
the tick's snapshot buffer, frozen when the tick ends and shown by its :class:`ArmState`
without copies, and the model terms the next tick's law reads. MjData's and Pinocchio's
arrays are taken as views once: each attribute read or slice per tick is a Python object
made, and with the caches cold after ``mj_step`` those cost several times their hot cost.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

from core.control.adaptive_stiffness import AdaptiveStiffness
from core.control.gripper import GripperController
from core.control.impedance import CartesianImpedance
from core.control.jit import check_arguments, entry_point
from core.control.robot_model import ARM_DOF, ArmDynamics, RobotModel
from core.control.tick_kernels import control_arm, sense_arm
from core.control.tick_layout import (
    C_ALPHA,
    C_DAMPING,
    C_DT,
    C_GAIN,
    C_H_FLANGE,
    C_H_TCP,
    C_MIRROR,
    C_T_BASE,
    CONSTANTS_SIZE,
    DYNAMICS,
    DYNAMICS_SIZE,
    E_ERROR,
    E_RATE,
    E_WIDTH,
    E_WIDTH_RATE,
    ERRORS_SIZE,
    SNAPSHOT,
    SNAPSHOT_SIZE,
)
from core.control.wrench_estimator import WrenchEstimator
from core.sim.cell_config import CellConfig
from core.sim.cell_state import ArmCommand, ArmState
from core.sim.held_views import HeldViews
from core.sim.scene import ArmHandle

_DOWN_TCP = np.diag([1.0, -1.0, -1.0])  # tool z along -z of the board
_NO_ACCEL = np.zeros(6)
_NO_ACCEL.setflags(write=False)
_TARGET = slice(*SNAPSHOT["T_board_target"][:2])
_STIFFNESS = slice(*SNAPSHOT["stiffness"][:2])
_WRENCH_TRUE = slice(*SNAPSHOT["wrench_true"][:2])
_ERROR = slice(E_ERROR, E_ERROR + 6)
# Both calls skip numba's per-call type dispatch. The sensing's arguments are the arm's own
# arrays or views it holds, checked once against the signature in CellArm.__init__; the law's
# are those too, or float arrays of fixed shapes by construction: the target pose (made here or
# from a checked ArmCommand), the command's twist, wrench and stiffness (ArmCommand converts
# and checks them), the adaptive stiffness and the posture (CartesianImpedance converts it).
_SENSE_ARM = entry_point(sense_arm)
_CONTROL_ARM = entry_point(control_arm)
_RATE = slice(E_RATE, E_RATE + 6)


class CellArm(HeldViews):
    """Controller state of one arm and its per-tick calls on ``data`` (the cell's MjData)."""

    def __init__(self, handle: ArmHandle, config: CellConfig, q_home: np.ndarray,
                 data: mujoco.MjData) -> None:
        self.handle = handle
        self.model = RobotModel(T_board_base=handle.T_board_base)
        self.impedance = CartesianImpedance(config.gains, q_home)
        self.adaptive = AdaptiveStiffness(config.adaptive)
        self.estimator = WrenchEstimator(config.estimator, config.control_dt_s)
        self.gripper = GripperController()
        self.command = ArmCommand()
        self.target = _DOWN_TCP
        self.default_stiffness = np.array(config.stiffness, dtype=float)
        self.stiffness = self.default_stiffness
        # The arm's addresses in one int64 array (qpos, qvel, actuators; tick_layout).
        self.index = np.concatenate([handle.qpos_adr, handle.dof_adr, handle.arm_actuators,
                                     [handle.finger_actuator]]).astype(np.int64)
        self.index.setflags(write=False)
        self._finger_actuator = int(handle.finger_actuator)
        self._q9_at, self._dq9_at = _slice(handle.qpos_adr), _slice(handle.dof_adr)
        self._data = data
        self._bind_views()
        self.constants = self._constants()
        self.snapshot = np.zeros(SNAPSHOT_SIZE)
        self.dynamics = np.zeros(DYNAMICS_SIZE)
        est = self.estimator
        check_arguments(sense_arm, self._qpos, self._qvel, self._actuator_force, self.index,
                        *self._pinocchio, self.constants, est.torque_noise(),
                        est.observer.state, est.filtered, self.snapshot, self.dynamics)
        self.errors = np.zeros(ERRORS_SIZE)
        check_arguments(control_arm, self._qpos, self._qvel, self.index, self.snapshot,
                        self.dynamics, np.eye(4), _NO_ACCEL, _NO_ACCEL, _NO_ACCEL,
                        self.default_stiffness, self.impedance.q_posture,
                        self.impedance.gain_vector, self._ctrl, self.errors)
        #: The tick's true wrench on the hand (6,) [N, N m], flange, board axes (None: zero);
        #: the cell sets it after sensing.
        self.wrench_true: np.ndarray | None = None

    def _bind_views(self) -> None:
        """Take the views of MjData and Pinocchio's data the tick reads (again for a copy).

        MjData's arrays live as long as the data, Pinocchio's as long as its data. The 9
        joints for Pinocchio are views when MuJoCo lays them out contiguously (it does), else
        gathered each tick.
        """
        d = self._data
        self._qpos, self._qvel, self._ctrl = d.qpos, d.qvel, d.ctrl
        self._actuator_force = d.actuator_force
        contiguous = isinstance(self._q9_at, slice) and isinstance(self._dq9_at, slice)
        self._q9 = d.qpos[self._q9_at] if contiguous else None
        self._dq9 = d.qvel[self._dq9_at] if contiguous else None
        self._pinocchio = self.model.computed_views()

    def _constants(self) -> np.ndarray:
        c = np.zeros(CONSTANTS_SIZE)
        tcp, flange = self.model.frame_placements()
        c[C_T_BASE:C_T_BASE + 16] = self.model.T_board_base.ravel()
        c[C_H_TCP:C_H_TCP + 16] = tcp.ravel()
        c[C_H_FLANGE:C_H_FLANGE + 16] = flange.ravel()
        c[C_DAMPING:C_DAMPING + 9] = self.model.damping
        c[C_MIRROR] = float(self.model.mirror_lower)
        est = self.estimator
        c[C_GAIN], c[C_DT], c[C_ALPHA] = est.observer.gain, est.dt_s, est.alpha
        c.setflags(write=False)
        return c

    def start(self) -> None:
        """A first snapshot buffer, for the sensing of a cell that has not stepped yet."""
        self.snapshot = np.empty(SNAPSHOT_SIZE)
        self.snapshot[_TARGET] = np.asarray(self.target, dtype=float).ravel()
        self.snapshot[_STIFFNESS] = self.stiffness

    def control(self, dt: float) -> None:
        """The impedance law, stiffness and gripper of one tick of ``dt`` [s]: writes ctrl."""
        cmd = self.command
        twist = cmd.twist
        if np.count_nonzero(twist):  # any(), without a ufunc reduction
            self.target = _integrate(self.target, twist, dt)
        if cmd.adaptive:
            stiffness = self.adaptive.stiffness
        else:
            stiffness = self.default_stiffness if cmd.stiffness is None else cmd.stiffness
        snapshot = np.empty(SNAPSHOT_SIZE)
        imp = self.impedance
        ok = _CONTROL_ARM(self._qpos, self._qvel, self.index, self.snapshot, self.dynamics,
                          self.target, twist, _NO_ACCEL, cmd.wrench, stiffness, imp.q_posture,
                          imp.gain_vector, self._ctrl, self.errors, snapshot)
        if not ok:
            raise np.linalg.LinAlgError("singular mass matrix or operational-space inertia")
        e = self.errors
        if cmd.adaptive:
            stiffness = self.adaptive.update(e[_ERROR], e[_RATE], dt)
            snapshot[_STIFFNESS] = stiffness
        self.stiffness = stiffness
        self.snapshot = snapshot
        force = self.gripper.update(float(e[E_WIDTH]), float(e[E_WIDTH_RATE]), dt)
        # One motor drives the mimic-coupled pair: it carries both fingers' force.
        self._ctrl[self._finger_actuator] = 2.0 * force

    def sense(self) -> None:
        """Pinocchio's terms and the wrench observer at the new state, into the tick's buffers.

        The snapshot buffer stays writable (its true wrench is zero) until :meth:`freeze`.
        """
        m = self.model
        if self._q9 is not None:
            pin.computeAllTerms(m.model, m.data, self._q9, self._dq9)
        else:
            pin.computeAllTerms(m.model, m.data, self._qpos[self._q9_at], self._qvel[self._dq9_at])
        dynamics = np.empty(DYNAMICS_SIZE)
        est = self.estimator
        ok = _SENSE_ARM(self._qpos, self._qvel, self._actuator_force, self.index,
                       *self._pinocchio, self.constants, est.torque_noise(),
                       est.observer.state, est.filtered, self.snapshot, dynamics)
        self.dynamics = dynamics
        if not ok:
            raise np.linalg.LinAlgError("singular flange Jacobian")

    def freeze(self) -> ArmState:
        """End the tick: the true wrench into the snapshot buffer, frozen, and its ArmState."""
        snapshot = self.snapshot
        if self.wrench_true is not None:
            snapshot[_WRENCH_TRUE] = self.wrench_true
        snapshot.setflags(write=False)
        return ArmState._packed(self.handle.name, self.gripper.state, snapshot)

    @property
    def tau(self) -> np.ndarray:
        """The joint torques applied over the last tick (7,), in [N m] (a read-only view)."""
        return self._field("tau")

    @property
    def dyn(self) -> ArmDynamics:
        """The model terms at the last sensed state (views of the tick's buffers; for tests)."""
        d = self.dynamics
        M = d[slice(*DYNAMICS["M"][:2])].reshape(9, 9)
        terms = {name: d[start:stop].reshape(shape) for name, (start, stop, shape)
                 in DYNAMICS.items() if name != "M"}
        return ArmDynamics._of(
            M=M[:ARM_DOF, :ARM_DOF], M_fingers=M[:ARM_DOF, ARM_DOF:], M_rows=M[:ARM_DOF],
            T_board_tcp=self._field("T_board_tcp"),
            T_board_flange=self._field("T_board_flange"), **terms,
        )

    def _field(self, name: str) -> np.ndarray:
        start, stop, shape = SNAPSHOT[name]
        return self.snapshot[start:stop].reshape(shape)


def _slice(addresses: np.ndarray) -> slice | np.ndarray:
    """``addresses`` as a slice when they run contiguously, else the index array itself."""
    a = np.asarray(addresses, dtype=int)
    if a.size and np.all(np.diff(a) == 1):
        return slice(int(a[0]), int(a[-1]) + 1)
    return a


def _integrate(T: np.ndarray, twist: np.ndarray, dt: float) -> np.ndarray:
    """Move pose ``T`` by board-frame twist (v, w) over ``dt`` [s]."""
    out = T.copy()
    out[:3, 3] += twist[:3] * dt
    w = twist[3:] * dt
    angle = float(np.linalg.norm(w))
    if angle > 0.0:
        R = np.empty(9)
        quat = np.empty(4)
        mujoco.mju_axisAngle2Quat(quat, w / angle, angle)
        mujoco.mju_quat2Mat(R, quat)
        out[:3, :3] = R.reshape(3, 3) @ T[:3, :3]
    return out
