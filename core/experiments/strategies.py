"""The two strategies of the clip experiment, as the experiment runs them.

- ``contact_aware``: the paper's skill (:func:`core.skills.clip_fixing_graph`); the experiment
  turns on its seat check (``ClipFixingParams.seat_margin_m`` and ``seat_check_s``). The
  paper's plain exit (past x_c and f_u < F_c) can hold while the cable is still between the
  lips: their resistance falls as the cable nears the lips' ridge, and on a low-friction clip
  it drops below F_c before the ridge is passed; besides, the arm's own damping takes up part
  of the push while it lunges forward, so the force it reads dips just as the lips yield. The
  plain skill then stopped pushing with the cable stuck in the mouth (robustness trials 12 and
  0 of seed 0).
- ``motion_only``: the paper's baseline, the same stretch, then 4 cm along -u whatever the
  contact, on a position-controlled robot: from its move on the arms track their commanded
  motion with the adapter's stiff ``position_stiffness`` (see
  :attr:`core.skills.cell_plant.CellPlant.position_control`).
"""

from __future__ import annotations

from dataclasses import dataclass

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


def make_strategy(name: str, params: ClipFixingParams) -> Strategy:
    """The strategy ``name`` (one of :data:`STRATEGIES`) with the experiment's parameters.

    Args:
        name: ``contact_aware`` or ``motion_only``.
        params: Thresholds, forces, speeds, limits and the seat check of both.
    """
    if name == CONTACT_AWARE:
        return Strategy(clip_fixing_graph(params))
    if name == MOTION_ONLY:
        return Strategy(motion_only_graph(params), POSITION_CONTROLLED_FROM)
    raise ParameterError(f"unknown strategy {name!r}; valid: {STRATEGIES}")
