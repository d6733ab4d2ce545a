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
