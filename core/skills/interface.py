"""The plain values a skill consumes each tick (Measurement) and emits (ArmCommands)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.errors import ParameterError
from core.skills._vectors import points3, vec3
from core.validate import finite


@dataclass(frozen=True)
class Measurement:
    """What the skill reads of the cell at one control tick, in the world frame.

    Attributes:
        t_s: Time of the reading, in [s]; must increase from tick to tick.
        x_leader_world: The leader's grasp point (the DLO head x_h; flange pose times the
            tool offset), in [m].  # (3,)
        f_leader_ext_N: Estimated external force the environment exerts on the leader, in
            [N].  # (3,)
        x_follower_world: The follower's grasp point, in [m], if known; not read by the
            clip-fixing skill.  # (3,)
        f_follower_ext_N: Estimated external force on the follower, in [N], if known; not read
            by the clip-fixing skill, which like the paper trusts the leader only (the follower
            also feels the previous fixture).  # (3,)
        shape_world: The cable's vertices S_t, in [m], if observed.  # (N, 3)
    """

    t_s: float
    x_leader_world: np.ndarray
    f_leader_ext_N: np.ndarray
    x_follower_world: np.ndarray | None = None
    f_follower_ext_N: np.ndarray | None = None
    shape_world: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "t_s", finite("t_s", self.t_s))
        object.__setattr__(self, "x_leader_world", vec3("x_leader_world", self.x_leader_world))
        object.__setattr__(self, "f_leader_ext_N", vec3("f_leader_ext_N", self.f_leader_ext_N))
        for name in ("x_follower_world", "f_follower_ext_N"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, vec3(name, value))
        if self.shape_world is not None:
            object.__setattr__(self, "shape_world", points3("shape_world", self.shape_world))


_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)


@dataclass(frozen=True)
class ArmCommand:
    """One arm's set-point for the next control period, in the world frame.

    An impedance-controller adapter integrates ``velocity_world`` into the Cartesian target
    position and adds ``force_world_N`` to the commanded wrench. With ``hold`` the adapter sets the
    target to the arm's current pose and applies no feed-forward force (velocity and force are then
    zero by construction).

    Attributes:
        velocity_world: Desired linear velocity of the target, in [m/s].  # (3,)
        force_world_N: Feed-forward force the arm exerts on the cable, in [N].  # (3,)
        hold: Freeze the target at the current pose and drop the feed-forward force.
    """

    velocity_world: np.ndarray
    force_world_N: np.ndarray
    hold: bool = False

    def __post_init__(self) -> None:
        velocity = vec3("velocity_world", self.velocity_world)
        force = vec3("force_world_N", self.force_world_N)
        if self.hold and (velocity.any() or force.any()):
            raise ParameterError("a holding ArmCommand must have zero velocity and zero force")
        object.__setattr__(self, "velocity_world", velocity)
        object.__setattr__(self, "force_world_N", force)

    @classmethod
    def holding(cls) -> ArmCommand:
        """The command that keeps the arm where it is and applies no force."""
        return cls(_ZERO3, _ZERO3, hold=True)


@dataclass(frozen=True)
class ArmCommands:
    """The commands for both arms at one tick."""

    leader: ArmCommand
    follower: ArmCommand
