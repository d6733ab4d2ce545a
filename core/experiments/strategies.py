"""The two strategies of the clip experiment, as the experiment runs them.

- ``contact_aware``: the paper's skill (:func:`core.skills.clip_fixing_graph`) with one
  addition to its push-in exit: the leader must have passed the contact point x_c along -u by
  at least ``seat_margin_m``, not just by any amount. The paper's test (past x_c and f_u < F_c)
  can hold while the cable is still between the lips: their resistance falls as the cable nears
  the lips' ridge, and on a low-friction clip it drops below F_c before the ridge is passed, so
  the skill stopped pushing with the cable stuck in the mouth (robustness trial 12 of seed 0,
  friction 0.22). The lips are a passage of about their radius plus the cable's radius along
  -u, and contact is detected somewhere inside it, so demanding that much travel past x_c
  carries the cable over the ridge before the loss of contact may count.
- ``motion_only``: the paper's baseline, the same stretch, then 4 cm along -u whatever the
  contact, on a position-controlled robot: from its move on the arms track their commanded
  motion with the adapter's stiff ``position_stiffness`` (see
  :attr:`core.skills.cell_plant.CellPlant.position_control`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from core import validate
from core.errors import ParameterError
from core.skills import (
    CONTACT_AWARE,
    MOTION_ONLY,
    ClipFixingParams,
    ClipTask,
    SkillGraph,
    SkillRunner,
    clip_fixing_graph,
    motion_only_graph,
)
from core.skills.motion_only import POSITION_CONTROLLED_FROM
from core.skills.triggers import AllOf, PastMark, Trigger

STRATEGIES: tuple[str, str] = (CONTACT_AWARE, MOTION_ONLY)


@dataclass(frozen=True)
class Strategy:
    """A strategy's skill graph and when the arms switch to position control.

    Attributes:
        graph: The skill graph.
        position_controlled_from: The node from which on the arms are position-controlled
            until the end, or None for force-controlled (impedance) arms throughout.
    """

    graph: SkillGraph
    position_controlled_from: str | None = None

    def __post_init__(self) -> None:
        node = self.position_controlled_from
        if node is not None:
            self.graph.node(node)  # raises SkillError for an unknown node

    @property
    def name(self) -> str:
        """The strategy's name, that of its graph."""
        return self.graph.name

    def start(self, task: ClipTask, params: ClipFixingParams) -> SkillRunner:
        """A runner of this strategy on ``task``, before its first tick."""
        return SkillRunner(self.graph, task, params.thresholds)


def with_seat_margin(graph: SkillGraph, margin_m: float) -> SkillGraph:
    """``graph`` with every :class:`PastMark` trigger demanding ``margin_m`` past its mark.

    PastMark triggers inside :class:`AllOf` are replaced too; every other edge stays as it is.
    """
    validate.non_negative("margin_m", margin_m)

    def deepen(trigger: Trigger) -> Trigger:
        if isinstance(trigger, PastMark):
            return dataclasses.replace(trigger, margin_m=margin_m)
        if isinstance(trigger, AllOf):
            return AllOf(tuple(deepen(part) for part in trigger.parts))
        return trigger

    edges = tuple(dataclasses.replace(e, trigger=deepen(e.trigger)) for e in graph.edges)
    return dataclasses.replace(graph, edges=edges)


def make_strategy(name: str, params: ClipFixingParams, seat_margin_m: float) -> Strategy:
    """The strategy ``name`` (one of :data:`STRATEGIES`) with the experiment's parameters.

    Args:
        name: ``contact_aware`` or ``motion_only``.
        params: Thresholds, forces, speeds and limits of both.
        seat_margin_m: The contact-aware skill's least travel past x_c before it may succeed,
            in [m] (0: the paper's plain test).
    """
    if name == CONTACT_AWARE:
        return Strategy(with_seat_margin(clip_fixing_graph(params), seat_margin_m))
    if name == MOTION_ONLY:
        return Strategy(motion_only_graph(params), POSITION_CONTROLLED_FROM)
    raise ParameterError(f"unknown strategy {name!r}; valid: {STRATEGIES}")
