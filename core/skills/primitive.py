"""Base class of the manipulation primitives (MPs): the nodes of a skill graph.

An MP is the leader's desired linear velocity and feed-forward force, expressed in the skill
frame (x' along the cable, u the clip opening, x' x u); the follower's set-point is derived from
the leader's by the primitive's :class:`Mirror` rule.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from enum import Enum
from typing import ClassVar, NamedTuple

import numpy as np

from core.skills.context import TickContext
from core.skills.interface import ArmCommand, ArmCommands
from core.skills.task import ClipTask


class Mirror(Enum):
    """How the follower's set-point follows the leader's: diagonal maps in the skill frame.

    Each member is a pair of diagonals, for the velocity and for the force.
    """

    SAME_KEEP_STRETCH = ((-1.0, 1.0, 1.0), (-1.0, 1.0, 1.0))
    """The follower "takes the same motion and forces as the leader" (contact establishment,
    push in), except the along-cable x' component: it stays opposite because the stretching force
    remains on for the whole skill (two arms pulling the same way would not tension the cable)."""

    STRETCH = ((0.0, 0.0, 0.0), (-1.0, -1.0, -1.0))
    """The paper's pre-contact stretching, f2 = -f1, x2_dot = -x1_dot = 0: its leader does not
    move, and when the slack take-up moves it the follower still holds (moving back along -x', it
    would draw the cable back through the fixtures behind)."""

    def velocity(self, velocity_skill: np.ndarray) -> np.ndarray:
        """The follower's velocity for the leader's ``velocity_skill`` (skill frame)."""
        return np.asarray(self.value[0]) * velocity_skill

    def force(self, force_skill: np.ndarray) -> np.ndarray:
        """The follower's force for the leader's ``force_skill`` (skill frame)."""
        return np.asarray(self.value[1]) * force_skill


class SkillSetpoint(NamedTuple):
    """The leader's set-point in skill-frame coordinates (x', u, x' x u)."""

    velocity_skill: np.ndarray  # (3,) in [m/s]
    force_skill_N: np.ndarray  # (3,) in [N]


class ManipulationPrimitive(ABC):
    """A node of a skill graph.

    Subclasses are frozen dataclasses with a ``name`` field (unique within a graph) and implement
    :meth:`leader_setpoint`. Class attributes: ``mirror`` (the follower rule), ``holds`` (both arms
    keep their pose and apply no force), ``terminal`` (the skill ends here) and ``succeeded``
    (a terminal node's outcome).
    """

    name: str
    mirror: ClassVar[Mirror] = Mirror.SAME_KEEP_STRETCH
    holds: ClassVar[bool] = False
    terminal: ClassVar[bool] = False
    succeeded: ClassVar[bool] = False

    @abstractmethod
    def leader_setpoint(self, ctx: TickContext) -> SkillSetpoint:
        """The leader's desired velocity and feed-forward force at this tick, skill frame."""

    def commands(self, ctx: TickContext, task: ClipTask) -> ArmCommands:
        """Both arms' world-frame commands at this tick."""
        setpoint = self.leader_setpoint(ctx)
        rotation = task.R_world_skill
        leader = ArmCommand(
            rotation @ setpoint.velocity_skill, rotation @ setpoint.force_skill_N, self.holds
        )
        follower = ArmCommand(
            rotation @ self.mirror.velocity(setpoint.velocity_skill),
            rotation @ self.mirror.force(setpoint.force_skill_N),
            self.holds,
        )
        return ArmCommands(leader, follower)


def skill_vector(along_cable: float = 0.0, along_u: float = 0.0) -> np.ndarray:
    """A skill-frame vector with the given x' and u components (no board-normal component)."""
    return np.array([along_cable, along_u, 0.0])
