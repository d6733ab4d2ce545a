"""Pre-contact stretching: pull the cable taut along x' (the paper's, and a slack take-up)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from core import validate
from core.skills.context import TickContext
from core.skills.primitive import ManipulationPrimitive, Mirror, SkillSetpoint, skill_vector


@dataclass(frozen=True)
class Stretch(ManipulationPrimitive):
    """x1_dot = 0, f1 = (f_s, 0, 0); follower x2_dot = -x1_dot, f2 = -f1 (paper, eq. stretching).

    The paper's stretch does not move: the force f_s on the compliant x' axes takes up only
    as much slack as the arms give under it (f_s over each arm's x' stiffness). With
    ``take_up_speed_m_s`` > 0 (an addition beyond the paper, off by default) the leader also
    moves along +x' while the status reads the cable slack (T = 0), for at most
    ``take_up_max_m``: slack longer than the compliance takes up is drawn out, and the node
    still leaves on T = 1 as in the paper. Only the leader moves: it holds the free head, so
    it draws the segment between the grasps taut, while a follower moving along -x' would draw
    the cable back through the fixtures behind it (:attr:`Mirror.STRETCH`: the follower's
    velocity is that of the paper's x1_dot = 0).

    Attributes:
        f_s_N: Stretching force magnitude f_s, in [N].
        take_up_speed_m_s: Speed of the leader along x' while T = 0, in [m/s] (0: the paper's).
        take_up_max_m: Farthest the leader moves so, in [m] (bounded by the node's time).
        name: Node name.
    """

    f_s_N: float
    take_up_speed_m_s: float = 0.0
    take_up_max_m: float = 0.0
    name: str = "stretch"
    mirror: ClassVar[Mirror] = Mirror.STRETCH

    def __post_init__(self) -> None:
        validate.positive("f_s_N", self.f_s_N)
        validate.non_negative("take_up_speed_m_s", self.take_up_speed_m_s)
        validate.non_negative("take_up_max_m", self.take_up_max_m)

    def leader_setpoint(self, ctx: TickContext) -> SkillSetpoint:
        """The stretching force along +x'; the take-up speed while the cable reads slack."""
        speed = 0.0
        if (self.take_up_speed_m_s > 0.0 and not ctx.status.tensity
                and ctx.t_node_s * self.take_up_speed_m_s < self.take_up_max_m):
            speed = self.take_up_speed_m_s
        return SkillSetpoint(skill_vector(along_cable=speed), skill_vector(along_cable=self.f_s_N))
