"""A recorded routing run: the ``clipwright route --record`` npz arrays, replayable frame by frame.

The npz is a ``clipwright.recording/1`` file (:mod:`core.recording.schema`); a frame uses its
core arrays: ``t`` (T,), ``q_leader`` and ``q_follower`` (T, 9), ``wrench_leader`` and
``wrench_follower`` (T, 6), ``cable_board`` (T, N, 3) and ``node`` (T,) strings; it is read with
``allow_pickle=False`` and within :class:`core.recording.RecordingBounds`. Wrenches are
[f_x, f_y, f_z, m_x, m_y, m_z] in [N] and [N m], expressed in the board frame; cable
vertices are in the board frame in [m] (z is the height above plane M).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from core.errors import InputError, SessionError
from core.sim.cell_state import ArmState, CellState
from core.tasks.recording import ARRAYS, RouteRecording


@dataclass(frozen=True)
class Frame:
    """One sample of a run.

    Attributes:
        t: Simulated time, in [s].
        q_leader: Leader joint positions (7 arm joints, 2 fingers), in [rad] and [m].  # (9,)
        q_follower: Follower joint positions, in [rad] and [m].  # (9,)
        wrench_leader: Estimated external wrench at the leader flange, board frame.  # (6,)
        wrench_follower: Estimated external wrench at the follower flange, board frame.  # (6,)
        cable_board: Cable vertices in the board frame, in [m].  # (N, 3)
        node: Name of the skill node (manipulation primitive) active at ``t``.
    """

    t: float
    q_leader: np.ndarray
    q_follower: np.ndarray
    wrench_leader: np.ndarray
    wrench_follower: np.ndarray
    cable_board: np.ndarray
    node: str

    @classmethod
    def from_cell_state(
        cls, state: CellState, node: str, q_fingers: dict[str, np.ndarray] | None = None
    ) -> Frame:
        """The frame of a simulated cell's snapshot.

        Args:
            state: The snapshot.
            node: The skill node active.
            q_fingers: Each arm's two finger slides (2,) in [m]; default half the gripper
                opening each.
        """
        return cls(
            t=state.time_s,
            q_leader=_arm_q(state.leader, None if q_fingers is None else q_fingers["leader"]),
            q_follower=_arm_q(
                state.follower, None if q_fingers is None else q_fingers["follower"]
            ),
            wrench_leader=state.leader.wrench_estimate,
            wrench_follower=state.follower.wrench_estimate,
            cable_board=state.cable_vertices,
            node=node,
        )


def next_primitive(starts: np.ndarray, index: int, count: int) -> int:
    """The first of the primitive ``starts`` after ``index``, else the last of ``count`` frames."""
    later = starts[starts > index]
    return int(later[0]) if later.size else count - 1


def previous_primitive(starts: np.ndarray, index: int) -> int:
    """The last of the primitive ``starts`` before ``index``, else 0."""
    earlier = starts[starts < index]
    return int(earlier[-1]) if earlier.size else 0


def _arm_q(arm: ArmState, fingers: np.ndarray | None) -> np.ndarray:
    """The (9,) joint vector of ``arm``: 7 joints [rad], then both fingers [m]."""
    if fingers is None:
        fingers = np.full(2, arm.gripper.width_m / 2)
    return np.r_[arm.q, fingers]


@dataclass(frozen=True)
class Recording(RouteRecording):
    """A whole run as stacked arrays, with replay helpers (see the module docstring).

    The value and its npz format are :class:`core.tasks.recording.RouteRecording`'s; a session
    additionally needs at least one sample, a cable of two or more vertices, finite values and
    strictly increasing time. Every problem is a :class:`SessionError`.
    """

    def __post_init__(self) -> None:
        try:
            super().__post_init__()
        except SessionError:
            raise
        except InputError as exc:
            raise SessionError(str(exc)) from None
        n = len(self)
        if n < 1 or self.t.ndim != 1:
            raise SessionError(f"recording: t must be a non-empty (T,) array, got {self.t.shape}")
        if self.cable_board.shape[1] < 2:
            raise SessionError(
                f"recording: cable_board needs at least 2 vertices, got {self.cable_board.shape}"
            )
        for name in ARRAYS[:-1]:
            if not np.all(np.isfinite(getattr(self, name))):
                raise SessionError(f"recording: {name} holds NaN or infinite values")
        if n > 1 and np.any(np.diff(self.t) <= 0.0):
            raise SessionError("recording: t must be strictly increasing")


    @property
    def duration(self) -> float:
        """Time from the first to the last sample, in [s]."""
        return float(self.t[-1] - self.t[0])

    def frame(self, index: int) -> Frame:
        """The sample at ``index`` (clamped to the recording)."""
        i = int(np.clip(index, 0, len(self) - 1))
        return Frame(
            t=float(self.t[i]),
            q_leader=self.q_leader[i],
            q_follower=self.q_follower[i],
            wrench_leader=self.wrench_leader[i],
            wrench_follower=self.wrench_follower[i],
            cable_board=self.cable_board[i],
            node=str(self.node[i]),
        )

    def index_at(self, t: float) -> int:
        """Index of the last sample at or before time ``t`` [s] (clamped)."""
        return int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self) - 1))

    def primitive_starts(self) -> np.ndarray:
        """Indices where a new skill node begins (the first sample included).  # (P,)."""
        changes = np.flatnonzero(self.node[1:] != self.node[:-1]) + 1
        return np.concatenate(([0], changes)).astype(int)

    def next_primitive(self, index: int) -> int:
        """Start index of the primitive after the one at ``index`` (the last sample if none)."""
        return next_primitive(self.primitive_starts(), index, len(self))

    def previous_primitive(self, index: int) -> int:
        """Start index of the primitive at ``index``, or of the one before if already there."""
        return previous_primitive(self.primitive_starts(), index)

    @classmethod
    def from_frames(cls, frames: Iterable[Frame]) -> Recording:
        """Stack frames (in time order) into a recording."""
        items = list(frames)
        if not items:
            raise SessionError("recording: no frames to stack")
        return cls(
            t=np.array([f.t for f in items]),
            q_leader=np.stack([f.q_leader for f in items]),
            q_follower=np.stack([f.q_follower for f in items]),
            wrench_leader=np.stack([f.wrench_leader for f in items]),
            wrench_follower=np.stack([f.wrench_follower for f in items]),
            cable_board=np.stack([f.cable_board for f in items]),
            node=np.array([f.node for f in items], dtype=str),
        )

    @classmethod
    def load(cls, path: str | os.PathLike) -> Recording:
        """Read a recording npz as :meth:`RouteRecording.load` does (``allow_pickle=False``).

        Raises:
            SessionError: The file is missing, not an npz, or lacks or misshapes an array.
        """
        try:
            return super().load(path)
        except SessionError:
            raise
        except InputError as exc:
            raise SessionError(str(exc)) from None
