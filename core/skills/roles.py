"""Which physical arm plays the skill's leader and which its follower.

The cell's two Pandas are named ``leader`` and ``follower`` after the roles they start in. The
roles are the skills' (paper, "Shape Tracking Skill"): the leader holds the cable on the head
side of the fixture being fixed, the follower grasps it on the tail side. A router may hand the
cable over so that the arms swap roles (:mod:`core.tasks.role_assignment`); everything that
speaks of a role goes through an :class:`ArmRoles` value, and everything physical (joints,
recordings) keeps the arms' own names.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from core.errors import ParameterError
from core.sim.scene import ARM_NAMES

Role = Literal["leader", "follower"]


@dataclass(frozen=True)
class ArmRoles:
    """The arm (by its name in the cell) in each role.

    Attributes:
        leader: The arm holding the cable on the head side.
        follower: The arm grasping it on the tail side.
    """

    leader: str = "leader"
    follower: str = "follower"

    def __post_init__(self) -> None:
        if {self.leader, self.follower} != set(ARM_NAMES):
            raise ParameterError(
                f"the roles must name each arm once, from {ARM_NAMES}; got leader "
                f"{self.leader!r} and follower {self.follower!r}")

    @property
    def swapped(self) -> ArmRoles:
        """The other assignment: the leader's arm follows and the follower's leads."""
        return ArmRoles(leader=self.follower, follower=self.leader)

    @property
    def is_swapped(self) -> bool:
        """Whether the arms play the roles opposite to their names."""
        return self.leader != ARM_NAMES[0]

    def arm(self, role: Role) -> str:
        """The arm in ``role``."""
        if role == "leader":
            return self.leader
        if role == "follower":
            return self.follower
        raise ParameterError(f"unknown role {role!r}; valid: 'leader', 'follower'")
