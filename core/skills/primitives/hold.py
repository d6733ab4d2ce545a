"""Hold: both arms keep their pose and apply no feed-forward force."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from core.skills.context import TickContext
from core.skills.primitive import ManipulationPrimitive, SkillSetpoint, skill_vector


@dataclass(frozen=True)
class Hold(ManipulationPrimitive):
    """Keep both arms still with no force (the Init node; base of the terminal nodes).

    Attributes:
        name: Node name.
    """

    name: str = "init"
    holds: ClassVar[bool] = True

    def leader_setpoint(self, ctx: TickContext) -> SkillSetpoint:
        """Zero velocity and zero force."""
        return SkillSetpoint(skill_vector(), skill_vector())
