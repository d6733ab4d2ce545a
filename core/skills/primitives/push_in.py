"""Push in: press the cable into the clip with a force along -u, the target standing still."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from core import validate
from core.skills.context import TickContext
from core.skills.primitive import ManipulationPrimitive, Mirror, SkillSetpoint, skill_vector


@dataclass(frozen=True)
class PushIn(ManipulationPrimitive):
    """x1_dot = 0, f1 = (f_s, 0, 0) + f_p (-u); the follower takes the same motion and force.

    Attributes:
        f_s_N: Stretching force kept on along x', in [N].
        f_p_N: Push force magnitude f_p along -u, in [N].
        name: Node name.
    """

    f_s_N: float
    f_p_N: float
    name: str = "push_in"
    mirror: ClassVar[Mirror] = Mirror.SAME_KEEP_STRETCH

    def __post_init__(self) -> None:
        validate.positive("f_s_N", self.f_s_N)
        validate.positive("f_p_N", self.f_p_N)

    def leader_setpoint(self, ctx: TickContext) -> SkillSetpoint:
        """Zero velocity, stretching force along +x' plus the push force along -u."""
        return SkillSetpoint(
            skill_vector(), skill_vector(along_cable=self.f_s_N, along_u=-self.f_p_N)
        )
