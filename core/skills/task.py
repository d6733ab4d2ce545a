"""The clip the skill works on and the skill frame (x' along the cable, u, board normal)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from core.errors import ParameterError
from core.skills._vectors import unit3, vec3

# The tangent may deviate this much from orthogonal to u before it is rejected (|cos| of 60 deg).
_MAX_TANGENT_COS = 0.5


@dataclass(frozen=True)
class ClipTask:
    """One clip-fixing task, all in the world frame.

    The skill frame has the axes x' = ``tangent_world`` (along the cable at the clip, pointing from
    the follower's grasp to the leader's grasp), u = ``opening_world`` (the clip's opening direction
    in the board plane; the cable enters the clip moving along -u) and their cross product x' x u
    (the board normal, up to its sign, which no primitive uses). u is kept exactly; the tangent is
    projected onto the plane normal to u so that the frame is orthonormal.

    Attributes:
        entry_world: The clip's entry point (the middle of its opening) in world, in [m].  # (3,)
        opening_world: Unit opening direction u in world.  # (3,)
        tangent_world: Unit cable tangent x' at the clip in world, orthogonal to u.  # (3,)
    """

    entry_world: np.ndarray
    opening_world: np.ndarray
    tangent_world: np.ndarray

    def __post_init__(self) -> None:
        entry = vec3("entry_world", self.entry_world)
        u = unit3("opening_world", self.opening_world)
        tangent = unit3("tangent_world", self.tangent_world)
        cos = float(tangent @ u)
        if abs(cos) > _MAX_TANGENT_COS:
            raise ParameterError(
                f"tangent_world must be roughly orthogonal to opening_world (|cos| <= "
                f"{_MAX_TANGENT_COS}), got |cos| = {abs(cos):.3f}"
            )
        tangent = tangent - cos * u
        tangent /= np.linalg.norm(tangent)
        tangent.setflags(write=False)
        object.__setattr__(self, "entry_world", entry)
        object.__setattr__(self, "opening_world", u)
        object.__setattr__(self, "tangent_world", tangent)

    @classmethod
    def on_board(
        cls,
        T_world_board: np.ndarray,
        entry_board: np.ndarray,
        opening_board: np.ndarray,
        tangent_board: np.ndarray,
    ) -> ClipTask:
        """A task from board-frame values (the layout's fixture position and opening).

        Args:
            T_world_board: Pose of the board frame in world (z normal to the board).  # (4, 4)
            entry_board: Clip entry (x, y, height above the board) in the board frame, in [m].
                # (3,)
            opening_board: Opening direction u in the board plane.  # (2,)
            tangent_board: Cable tangent x' in the board plane, follower to leader.  # (2,)
        """
        T = np.asarray(T_world_board, dtype=float)
        if T.shape != (4, 4) or not np.allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-6):
            raise ParameterError("T_world_board must be a (4, 4) rigid transform")
        entry = vec3("entry_board", entry_board)
        planar = {}
        for name, value in (("opening_board", opening_board), ("tangent_board", tangent_board)):
            xy = np.asarray(value, dtype=float).reshape(-1)
            if xy.shape != (2,):
                raise ParameterError(f"{name} must be a 2-vector in the board plane, got {xy}")
            planar[name] = T[:3, :3] @ np.array([xy[0], xy[1], 0.0])
        return cls(T[:3, :3] @ entry + T[:3, 3], planar["opening_board"], planar["tangent_board"])

    @cached_property
    def normal_world(self) -> np.ndarray:
        """Third skill axis x' x u (normal to the board plane), in world.  # (3,)."""
        out = np.cross(self.tangent_world, self.opening_world)
        out.setflags(write=False)
        return out

    @cached_property
    def R_world_skill(self) -> np.ndarray:
        """Rotation from skill to world coordinates; columns x', u, x' x u.  # (3, 3)."""
        out = np.column_stack([self.tangent_world, self.opening_world, self.normal_world])
        out.setflags(write=False)
        return out

    def depth(self, x_world: np.ndarray) -> float:
        """How far the point ``x_world`` has passed the entry along -u, in [m] (< 0 above it)."""
        return float((np.asarray(x_world, dtype=float) - self.entry_world) @ -self.opening_world)
