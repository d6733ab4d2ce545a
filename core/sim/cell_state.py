"""Values crossing the :class:`core.sim.cell.Cell` interface: arm commands and frozen snapshots.

Everything is in the board frame and SI units. Wrenches are 6-vectors (force [N], torque
[N m]); the estimated and true wrenches are those the environment exerts *on* the arm, taken at
the flange origin in board axes. The commanded ``wrench`` is the one the arm applies *to* the
environment (the paper's f^d).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np

from core.control.gripper import GripperCommand, GripperState
from core.control.tick_layout import SNAPSHOT
from core.errors import ParameterError
from core.validate import frozen_array

#: Per-entry tolerance on R R^T = I: numpy.allclose's (atol 1e-6, rtol 1e-5) against I.
_OFF_DIAGONAL_TOL = 1e-6
_DIAGONAL_TOL = 1e-6 + 1e-5
# The commands' default zero twist and wrench, shared: a read-only view of a read-only array
# (it cannot be made writable again), so a command made without them copies nothing.
_ZEROS_BASE = np.zeros(6)
_ZEROS_BASE.setflags(write=False)
_ZERO6 = _ZEROS_BASE[:]


def _zero6() -> np.ndarray:
    return _ZERO6


def _finite_array(value: object, name: str, shape: tuple[int, ...]) -> np.ndarray:
    return frozen_array(value, name=name, shape=shape, require_finite=True)


def _is_rotation(R: np.ndarray) -> bool:
    """Whether ``R`` (3, 3) is orthonormal with determinant +1 (a command is checked per tick).

    On Python floats (several times cheaper than numpy on a 3x3): each entry of the symmetric
    ``R R^T`` within numpy.allclose's tolerance (atol 1e-6, rtol 1e-5) of the identity's.
    """
    rows = R.tolist()
    for r in range(3):
        x = rows[r]
        for s in range(r, 3):
            y = rows[s]
            off = x[0] * y[0] + x[1] * y[1] + x[2] * y[2] - (1.0 if r == s else 0.0)
            if not abs(off) <= (_DIAGONAL_TOL if r == s else _OFF_DIAGONAL_TOL):
                return False
    (a, b, c), (d, e, f), (g, h, i) = rows
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g) >= 0.0


@dataclass(frozen=True)
class ArmCommand:
    """What one arm should do from now on (see :meth:`Cell.set_command`).

    Attributes:
        T_board_tcp: New target TCP pose x*; None keeps the current target.  # (4, 4)
        twist: Desired TCP velocity x_dot^d (v [m/s], w [rad/s]); the target moves with it
            every tick.  # (6,)
        wrench: Feed-forward wrench f^d the TCP applies to the environment ([N], [N m]).  # (6,)
        stiffness: Fixed Cartesian stiffness ([N/m] x3, [N m/rad] x3); None: the cell's
            default.  # (6,)
        adaptive: Use the adaptive stiffness K_c(t) instead of a fixed one.
        gripper: New gripper goal; None keeps the last one.
    """

    T_board_tcp: np.ndarray | None = None
    twist: np.ndarray = field(default_factory=_zero6)
    wrench: np.ndarray = field(default_factory=_zero6)
    stiffness: np.ndarray | None = None
    adaptive: bool = False
    gripper: GripperCommand | None = None

    def __post_init__(self) -> None:
        if self.T_board_tcp is not None:
            T = _finite_array(self.T_board_tcp, "T_board_tcp", (4, 4))
            if not _is_rotation(T[:3, :3]):
                raise ParameterError("T_board_tcp must hold a proper rotation matrix")
            object.__setattr__(self, "T_board_tcp", T)
        for name in ("twist", "wrench"):
            value = getattr(self, name)
            if value is not _ZERO6:  # the default is checked and frozen already
                object.__setattr__(self, name, _finite_array(value, name, (6,)))
        if self.stiffness is not None:
            k = _finite_array(self.stiffness, "stiffness", (6,))
            if np.any(k < 0.0):
                raise ParameterError(f"stiffness must be >= 0, got {k}")
            object.__setattr__(self, "stiffness", k)


@dataclass(frozen=True)
class ArmState:
    """One arm after a control tick.

    Attributes:
        name: ``leader`` or ``follower``.
        q: Arm joint positions, in [rad].  # (7,)
        dq: Arm joint velocities, in [rad/s].  # (7,)
        tau: Joint torques applied over the tick, in [N m].  # (7,)
        T_board_flange: Flange (``panda_link8``) pose.  # (4, 4)
        T_board_tcp: TCP (``panda_hand_tcp``) pose.  # (4, 4)
        T_board_target: Current impedance target x*.  # (4, 4)
        wrench_estimate: Estimated external wrench on the flange.  # (6,)
        wrench_true: True contact (plus applied) wrench on hand and fingers, at the flange.  # (6,)
        stiffness: Cartesian stiffness used this tick.  # (6,)
        gripper: Finger opening, force and grasp flag.
    """

    name: str
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    T_board_flange: np.ndarray
    T_board_tcp: np.ndarray
    T_board_target: np.ndarray
    wrench_estimate: np.ndarray
    wrench_true: np.ndarray
    stiffness: np.ndarray
    gripper: GripperState

    def __post_init__(self) -> None:
        for name in ("q", "dq", "tau", "T_board_flange", "T_board_tcp", "T_board_target",
                     "wrench_estimate", "wrench_true", "stiffness"):
            value = np.array(getattr(self, name), dtype=float)
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @classmethod
    def _packed(cls, name: str, gripper: GripperState, buffer: np.ndarray) -> ArmState:
        """An ArmState whose arrays are read-only views of ``buffer``, a frozen float array.

        ``buffer`` holds the fields as :data:`core.control.tick_layout.SNAPSHOT` lays them out;
        the cell's compiled tick writes it fresh each tick and freezes it (its views cannot be
        made writable again). A view is made on the field's first read and kept: most ticks'
        snapshots are never read, and making nine views per arm and tick cost more than the
        arithmetic that fills them.
        """
        out = object.__new__(_PackedArmState)
        out.__dict__.update(name=name, gripper=gripper, _buffer=buffer)
        return out

    @property
    def tcp_position(self) -> np.ndarray:
        """TCP position (3,), in [m]."""
        return self.T_board_tcp[:3, 3]


class _PackedArmState(ArmState):
    """An :class:`ArmState` of the cell's: its arrays are views of one buffer, made when read."""

    def __getattr__(self, name: str) -> np.ndarray:
        # Called only for what the instance dictionary lacks: a field not read yet.
        try:
            start, stop, shape = SNAPSHOT[name]
            buffer = self.__dict__["_buffer"]
        except KeyError:
            raise AttributeError(
                f"{type(self).__name__!r} object has no attribute {name!r}") from None
        value = buffer[start:stop].reshape(shape)
        self.__dict__[name] = value
        return value


class ClipStatus(NamedTuple):
    """A clip's name (its fixture id) and whether the cable is seated in it."""

    name: str
    state: str


#: The seat rule a snapshot applies to its own vertices: (V, 3) [m] -> each clip's status.
ClipRule = Callable[[np.ndarray], tuple[ClipStatus, ...]]


@dataclass(frozen=True, init=False)
class CellState:
    """A frozen snapshot of the whole cell.

    Args:
        time_s: Simulated time, in [s].
        leader: The leader arm.
        follower: The follower arm.
        cable_vertices: Cable centre line, in [m] (copied).  # (V, 3)
        clips: Each clip's state, given directly (ignored when ``clip_rule`` is given).
        clip_rule: The seat rule that gives :attr:`clips` from ``cable_vertices``, applied on
            the first read of :attr:`clips` (see there).

    Attributes:
        time_s: Simulated time, in [s].
        leader: The leader arm.
        follower: The follower arm.
        cable_vertices: Cable centre line, in [m]; (0, 3) without cable.  # (V, 3)
    """

    time_s: float
    leader: ArmState
    follower: ArmState
    cable_vertices: np.ndarray

    def __init__(
        self,
        time_s: float,
        leader: ArmState,
        follower: ArmState,
        cable_vertices: np.ndarray,
        clips: tuple[ClipStatus, ...] = (),
        *,
        clip_rule: ClipRule | None = None,
    ) -> None:
        vertices = np.array(cable_vertices, dtype=float).reshape(-1, 3)
        vertices.setflags(write=False)
        # The dataclass is frozen: its fields go straight into the instance dictionary.
        self.__dict__.update(time_s=time_s, leader=leader, follower=follower,
                             cable_vertices=vertices, _clip_rule=clip_rule)
        if clip_rule is None:
            self.__dict__["clips"] = tuple(clips)  # what the cached property would hold

    @classmethod
    def _own(cls, time_s: float, leader: ArmState, follower: ArmState,
             cable_vertices: np.ndarray, clip_rule: ClipRule) -> CellState:
        """A snapshot that takes ``cable_vertices`` (V, 3), a fresh float array, as it is.

        The cell's per-tick form: it freezes the array in place instead of copying it again.
        """
        cable_vertices.setflags(write=False)
        out = object.__new__(cls)
        out.__dict__.update(time_s=time_s, leader=leader, follower=follower,
                            cable_vertices=cable_vertices, _clip_rule=clip_rule)
        return out

    @cached_property
    def clips(self) -> tuple[ClipStatus, ...]:
        """Each clip's state (``empty`` / ``seated``), in layout order.

        A pure function of the snapshot's own (frozen) vertices, worked out on the first read
        and kept: it is ground truth for scoring and recording, which read a small share of the
        ticks, while the cell makes a snapshot every tick.
        """
        return self._clip_rule(self.cable_vertices)

    def arm(self, name: str) -> ArmState:
        """The arm called ``name``."""
        if name == "leader":
            return self.leader
        if name == "follower":
            return self.follower
        raise ParameterError(f"unknown arm {name!r}; valid: ('leader', 'follower')")

    @property
    def seated(self) -> tuple[str, ...]:
        """Names of the clips holding the cable."""
        return tuple(c.name for c in self.clips if c.state == "seated")
