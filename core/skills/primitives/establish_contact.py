"""Contact establishment: move the taut cable along -u until the clip resists."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from core import validate
from core.skills.context import TickContext
from core.skills.primitive import ManipulationPrimitive, Mirror, SkillSetpoint, skill_vector


@dataclass(frozen=True)
class EstablishContact(ManipulationPrimitive):
    """x1_dot = -u * speed, f1 = (f_s, 0, 0); the follower takes the same motion (paper).

    Attributes:
        f_s_N: Stretching force kept on along x', in [N].
        speed_m_s: Approach speed along -u, in [m/s] (the paper's unit -u, scaled).
        name: Node name.
    """

    f_s_N: float
    speed_m_s: float
    name: str = "establish_contact"
    mirror: ClassVar[Mirror] = Mirror.SAME_KEEP_STRETCH

    def __post_init__(self) -> None:
        validate.positive("f_s_N", self.f_s_N)
        validate.positive("speed_m_s", self.speed_m_s)

    def leader_setpoint(self, ctx: TickContext) -> SkillSetpoint:
        """Velocity along -u, the stretching force along +x'."""
        return SkillSetpoint(
            skill_vector(along_u=-self.speed_m_s), skill_vector(along_cable=self.f_s_N)
        )
