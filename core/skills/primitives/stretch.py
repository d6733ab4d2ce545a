"""Pre-contact stretching: pull the cable taut along x' without moving."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from core import validate
from core.skills.context import TickContext
from core.skills.primitive import ManipulationPrimitive, Mirror, SkillSetpoint, skill_vector


@dataclass(frozen=True)
class Stretch(ManipulationPrimitive):
    """x1_dot = 0, f1 = (f_s, 0, 0); follower x2_dot = -x1_dot, f2 = -f1 (paper, eq. stretching).

    Attributes:
        f_s_N: Stretching force magnitude f_s, in [N].
        name: Node name.
    """

    f_s_N: float
    name: str = "stretch"
    mirror: ClassVar[Mirror] = Mirror.OPPOSITE

    def __post_init__(self) -> None:
        validate.positive("f_s_N", self.f_s_N)

    def leader_setpoint(self, ctx: TickContext) -> SkillSetpoint:
        """Zero velocity, the stretching force along +x'."""
        return SkillSetpoint(skill_vector(), skill_vector(along_cable=self.f_s_N))
