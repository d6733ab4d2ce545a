"""Edge triggers: small frozen predicates on the tick's status, forces, position and time.

Each trigger says whether it holds at a tick (:meth:`Trigger.holds`), which values it read
(:meth:`Trigger.values`, recorded in the transition log) and what it means
(:attr:`Trigger.description`). Triggers are stateless; debouncing (a trigger must hold for n
consecutive ticks) is a property of the graph edge and hysteresis one of the status estimator.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from core import validate
from core.errors import ParameterError
from core.shape.curve import plane_crossings
from core.skills.context import TickContext

# Commanded travel counts as reached this close to the goal (float sums of v * dt).
TRAVEL_TOLERANCE_M = 1e-9


class Trigger(ABC):
    """A condition on a :class:`~core.skills.context.TickContext`."""

    @property
    @abstractmethod
    def description(self) -> str:
        """Human-readable condition, e.g. ``"f_u > 5 N"``."""

    @abstractmethod
    def holds(self, ctx: TickContext) -> bool:
        """Whether the condition is met at this tick."""

    @abstractmethod
    def values(self, ctx: TickContext) -> dict[str, float]:
        """The values the condition read at this tick, by name with unit suffix."""


@dataclass(frozen=True)
class Always(Trigger):
    """Holds at every tick (leaves the Init node at once)."""

    @property
    def description(self) -> str:
        """Condition text."""
        return "always"

    def holds(self, ctx: TickContext) -> bool:
        """Always true."""
        return True

    def values(self, ctx: TickContext) -> dict[str, float]:
        """Nothing is read."""
        return {}


@dataclass(frozen=True)
class TensityIs(Trigger):
    """The tensity flag T has the given value."""

    taut: bool = True

    @property
    def description(self) -> str:
        """Condition text."""
        return f"T = {int(self.taut)}"

    def holds(self, ctx: TickContext) -> bool:
        """Compare T."""
        return ctx.status.tensity == self.taut

    def values(self, ctx: TickContext) -> dict[str, float]:
        """T and the tension it came from."""
        return {"T": float(ctx.status.tensity), "tension_N": ctx.tension_N}


@dataclass(frozen=True)
class ContactIs(Trigger):
    """The contact flag C has the given value (C is only ever 1 while T = 1)."""

    touching: bool = True

    @property
    def description(self) -> str:
        """Condition text."""
        return f"C = {int(self.touching)}"

    def holds(self, ctx: TickContext) -> bool:
        """Compare C."""
        return ctx.status.contact == self.touching

    def values(self, ctx: TickContext) -> dict[str, float]:
        """C and the force f_u it came from."""
        return {"C": float(ctx.status.contact), "f_u_N": ctx.f_u_N}


@dataclass(frozen=True)
class ForceNormAbove(Trigger):
    """The external force magnitude exceeds a limit: |f_ext| > ``limit_N``."""

    limit_N: float

    def __post_init__(self) -> None:
        validate.positive("limit_N", self.limit_N)

    @property
    def description(self) -> str:
        """Condition text."""
        return f"|f_ext| > {self.limit_N:g} N"

    def holds(self, ctx: TickContext) -> bool:
        """Compare |f_ext|."""
        return float(np.linalg.norm(ctx.f_ext_N)) > self.limit_N

    def values(self, ctx: TickContext) -> dict[str, float]:
        """The force magnitude."""
        return {"f_norm_N": float(np.linalg.norm(ctx.f_ext_N))}


@dataclass(frozen=True)
class ElapsedAbove(Trigger):
    """The skill has run longer than a limit: t > ``limit_s`` (since the skill started)."""

    limit_s: float

    def __post_init__(self) -> None:
        validate.positive("limit_s", self.limit_s)

    @property
    def description(self) -> str:
        """Condition text."""
        return f"t > {self.limit_s:g} s"

    def holds(self, ctx: TickContext) -> bool:
        """Compare the skill time."""
        return ctx.t_s > self.limit_s

    def values(self, ctx: TickContext) -> dict[str, float]:
        """The skill time."""
        return {"t_s": ctx.t_s}


@dataclass(frozen=True)
class PastMark(Trigger):
    """The leader is further along -u than a remembered position: x_m . (-u) < x_t . (-u).

    ``margin_m`` demands that much extra depth (0: the paper's strict inequality).
    """

    mark: str = "x_c"
    margin_m: float = 0.0

    def __post_init__(self) -> None:
        validate.non_negative("margin_m", self.margin_m)

    @property
    def description(self) -> str:
        """Condition text."""
        extra = f" + {self.margin_m:g} m" if self.margin_m else ""
        return f"past {self.mark}{extra} along -u"

    def _past_m(self, ctx: TickContext) -> float:
        if self.mark not in ctx.marks:
            raise ParameterError(
                f"trigger {self.description!r} needs the mark {self.mark!r}, which no earlier "
                f"transition recorded (recorded: {sorted(ctx.marks)})"
            )
        return ctx.depth_m - ctx.task.depth(ctx.marks[self.mark])

    def holds(self, ctx: TickContext) -> bool:
        """Compare the depth with the mark's depth."""
        return self._past_m(ctx) > self.margin_m

    def values(self, ctx: TickContext) -> dict[str, float]:
        """How far past the mark the leader is."""
        return {f"past_{self.mark}_m": self._past_m(ctx)}


@dataclass(frozen=True)
class TravelAtLeast(Trigger):
    """The commanded target has travelled ``distance_m`` along -u since the node was entered."""

    distance_m: float

    def __post_init__(self) -> None:
        validate.positive("distance_m", self.distance_m)

    @property
    def description(self) -> str:
        """Condition text."""
        return f"travel >= {self.distance_m:g} m along -u"

    def holds(self, ctx: TickContext) -> bool:
        """Compare the commanded travel."""
        return ctx.travel_m >= self.distance_m - TRAVEL_TOLERANCE_M

    def values(self, ctx: TickContext) -> dict[str, float]:
        """The commanded travel."""
        return {"travel_m": ctx.travel_m}


@dataclass(frozen=True)
class Stalled(Trigger):
    """The leader does not move along -u: its measured speed there is below ``speed_m_s``.

    Held for a while under a push it says the cable meets something the push does not move.
    """

    speed_m_s: float

    def __post_init__(self) -> None:
        validate.positive("speed_m_s", self.speed_m_s)

    @property
    def description(self) -> str:
        """Condition text."""
        return f"leader stalled along -u (|speed| < {self.speed_m_s:g} m/s)"

    def holds(self, ctx: TickContext) -> bool:
        """Compare the measured speed along -u."""
        return abs(ctx.depth_rate_m_s) < self.speed_m_s

    def values(self, ctx: TickContext) -> dict[str, float]:
        """The measured speed along -u."""
        return {"depth_rate_m_s": ctx.depth_rate_m_s}


@dataclass(frozen=True)
class ShapeInSeat(Trigger):
    """S_t runs through the clip's seat: the status's shape, not a force, says it is in.

    The shape must cross the clip's middle plane (through the entry, normal to x') between
    ``behind_m`` and ``depth_m`` behind the entry along -u, and within ``half_height_m`` of
    the entry along the board normal (a cable lying on top of the clip crosses higher).
    Without a perceived shape it does not hold.

    Attributes:
        behind_m: Least depth of the crossing behind the entry (the lip line), in [m]: the
            perception's margin, as a seated cable rests at least the lip's and its own
            radius behind it.
        depth_m: The seat's back wall behind the entry, in [m].
        half_height_m: Largest distance of the crossing from the entry along the board
            normal, in [m].
    """

    behind_m: float
    depth_m: float
    half_height_m: float

    def __post_init__(self) -> None:
        validate.non_negative("behind_m", self.behind_m)
        validate.positive("half_height_m", self.half_height_m)
        if self.depth_m <= self.behind_m:
            raise ParameterError(f"depth_m ({self.depth_m:g} m) must exceed behind_m "
                                 f"({self.behind_m:g} m): the seat would be empty")

    @property
    def description(self) -> str:
        """Condition text."""
        return (f"S_t in the seat ({self.behind_m:g} to {self.depth_m:g} m behind the entry, "
                f"within {self.half_height_m:g} m of its height)")

    def _seated_depths(self, ctx: TickContext) -> np.ndarray:
        """Depths behind the entry [m] of the shape's crossings inside the seat, (K,)."""
        shape = ctx.status.shape
        if shape is None:
            return np.empty(0)
        task = ctx.task
        normal = np.cross(task.tangent_world, task.opening_world)
        offset = shape - task.entry_world
        local = np.c_[offset @ -task.opening_world, offset @ task.tangent_world, offset @ normal]
        crossings = plane_crossings(local, axis=1)
        inside = ((crossings[:, 0] > self.behind_m) & (crossings[:, 0] < self.depth_m)
                  & (np.abs(crossings[:, 2]) < self.half_height_m))
        return crossings[inside, 0]

    def holds(self, ctx: TickContext) -> bool:
        """Whether a crossing of S_t lies in the seat."""
        return bool(len(self._seated_depths(ctx)))

    def values(self, ctx: TickContext) -> dict[str, float]:
        """The depth of the seated crossing behind the entry (NaN if none)."""
        depths = self._seated_depths(ctx)
        return {"seat_depth_m": float(depths[0]) if len(depths) else float("nan")}


@dataclass(frozen=True)
class AllOf(Trigger):
    """Every one of ``parts`` holds."""

    parts: tuple[Trigger, ...]

    def __post_init__(self) -> None:
        parts = tuple(self.parts)
        if not parts or not all(isinstance(p, Trigger) for p in parts):
            raise ParameterError("AllOf needs at least one Trigger")
        object.__setattr__(self, "parts", parts)

    @property
    def description(self) -> str:
        """Condition text."""
        return " and ".join(p.description for p in self.parts)

    def holds(self, ctx: TickContext) -> bool:
        """True when all parts hold."""
        return all(p.holds(ctx) for p in self.parts)

    def values(self, ctx: TickContext) -> dict[str, float]:
        """The union of the parts' values."""
        out: dict[str, float] = {}
        for part in self.parts:
            out.update(part.values(ctx))
        return out
