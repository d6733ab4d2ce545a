"""The two strategies of the clip experiment, as the experiment runs them.

- ``contact_aware``: the paper's skill (:func:`core.skills.clip_fixing_graph`) with two
  additions to its push-in exit (past x_c and f_u < F_c). The paper's test can hold while the
  cable is still between the lips: their resistance falls as the cable nears the lips' ridge,
  and on a low-friction clip it drops below F_c before the ridge is passed; besides, the arm's
  own damping takes up part of the push while it lunges forward, so the force it reads dips
  just as the lips yield. The skill then stopped pushing with the cable stuck in the mouth
  (robustness trials 12 and 0 of seed 0). So (1) the leader must have passed x_c along -u by
  at least ``seat_margin_m``, not just by any amount: the lips are a passage of about their
  radius plus the cable's radius along -u and contact is detected inside it; (2) the exit
  condition must hold for ``seat_check_ticks`` consecutive ticks, while the push goes on, not
  just the skill's debounce: a cable hovering at the ridge reads f_u about at the release
  level and either reads above it again within the check or is pushed over the ridge, where
  the lips pull it in and f_u falls to about zero.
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
    Edge,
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


def with_seat_check(graph: SkillGraph, margin_m: float, check_ticks: int | None = None
                    ) -> SkillGraph:
    """``graph`` with every :class:`PastMark` trigger demanding ``margin_m`` past its mark.

    PastMark triggers inside :class:`AllOf` are replaced too, and the edges holding one wait
    ``check_ticks`` consecutive ticks (None: their own debounce); every other edge stays as it
    is.
    """
    validate.non_negative("margin_m", margin_m)
    if check_ticks is not None:
        validate.at_least("check_ticks", check_ticks, 1)

    def deepen(trigger: Trigger) -> Trigger:
        if isinstance(trigger, PastMark):
            return dataclasses.replace(trigger, margin_m=margin_m)
        if isinstance(trigger, AllOf):
            return AllOf(tuple(deepen(part) for part in trigger.parts))
        return trigger

    def check(edge: Edge) -> Edge:
        trigger = deepen(edge.trigger)
        if trigger == edge.trigger:
            return edge
        ticks = edge.hold_ticks if check_ticks is None else check_ticks
        return dataclasses.replace(edge, trigger=trigger, hold_ticks=ticks)

    return dataclasses.replace(graph, edges=tuple(check(e) for e in graph.edges))


def make_strategy(name: str, params: ClipFixingParams, seat_margin_m: float,
                  seat_check_ticks: int | None = None) -> Strategy:
    """The strategy ``name`` (one of :data:`STRATEGIES`) with the experiment's parameters.

    Args:
        name: ``contact_aware`` or ``motion_only``.
        params: Thresholds, forces, speeds and limits of both.
        seat_margin_m: The contact-aware skill's least travel past x_c before it may succeed,
            in [m] (0: the paper's plain test).
        seat_check_ticks: Consecutive ticks its exit condition must hold while it still
            pushes (None: the skill's debounce).
    """
    if name == CONTACT_AWARE:
        graph = with_seat_check(clip_fixing_graph(params), seat_margin_m, seat_check_ticks)
        return Strategy(graph)
    if name == MOTION_ONLY:
        return Strategy(motion_only_graph(params), POSITION_CONTROLLED_FROM)
    raise ParameterError(f"unknown strategy {name!r}; valid: {STRATEGIES}")
