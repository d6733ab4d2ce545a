"""Pure motion along -u by a fixed distance (the motion-only baseline), stretching kept on."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from core import validate
from core.skills.context import TickContext
from core.skills.primitive import ManipulationPrimitive, Mirror, SkillSetpoint, skill_vector


@dataclass(frozen=True)
class Move(ManipulationPrimitive):
    """x1_dot = -u * speed until the commanded travel reaches ``distance_m``; f1 = (f_s, 0, 0).

    The last tick's speed is cut so the commanded target lands on ``distance_m`` exactly when the
    control period stays constant (the previous period predicts the next one). Pair it with a
    :class:`~core.skills.triggers.TravelAtLeast` edge of the same distance.

    Attributes:
        f_s_N: Stretching force kept on along x', in [N].
        speed_m_s: Speed along -u, in [m/s].
        distance_m: Commanded travel along -u, in [m].
        name: Node name.
    """

    f_s_N: float
    speed_m_s: float
    distance_m: float
    name: str = "move"
    mirror: ClassVar[Mirror] = Mirror.SAME_KEEP_STRETCH

    def __post_init__(self) -> None:
        validate.positive("f_s_N", self.f_s_N)
        validate.positive("speed_m_s", self.speed_m_s)
        validate.positive("distance_m", self.distance_m)

    def leader_setpoint(self, ctx: TickContext) -> SkillSetpoint:
        """Velocity along -u (cut on the last period), the stretching force along +x'."""
        remaining = max(self.distance_m - ctx.travel_m, 0.0)
        speed = self.speed_m_s
        if ctx.dt_s > 0.0:
            speed = min(speed, remaining / ctx.dt_s)
        return SkillSetpoint(skill_vector(along_u=-speed), skill_vector(along_cable=self.f_s_N))
