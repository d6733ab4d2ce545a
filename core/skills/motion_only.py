"""The pure-motion baseline of the paper's clip experiment: stretch, then move 4 cm along -u.

The paper's baseline is "purely motion control", a position-controlled robot: from the move
on (:data:`POSITION_CONTROLLED_FROM`) an adapter should track the commanded motion stiffly on
every axis rather than comply, keeping only the stretching force fed forward.
"""

from __future__ import annotations

from core import validate
from core.skills.clip_fixing import ClipFixingParams
from core.skills.graph import Edge, SkillGraph, guard_edges
from core.skills.primitives import Error, Hold, Move, Stretch, Success
from core.skills.runner import SkillRunner
from core.skills.task import ClipTask
from core.skills.triggers import Always, TensityIs, TravelAtLeast

MOTION_ONLY = "motion_only"
MOVE_DISTANCE_M = 0.04  # paper, "Clip Fixing": the movement in u is set as 4 cm
#: The node from which on the baseline's arms are position-controlled (to the end).
POSITION_CONTROLLED_FROM = "move"


def motion_only_graph(
    params: ClipFixingParams | None = None, distance_m: float = MOVE_DISTANCE_M
) -> SkillGraph:
    """Init -> stretch (same as the skill) -> move ``distance_m`` along -u -> done, + Error.

    The move ignores contact: it ends when the commanded target has travelled ``distance_m``,
    wherever the cable is. Its terminal node ``done`` means the motion finished, not that the
    cable is seated. The same safety edges as the skill apply.
    """
    p = params or ClipFixingParams()
    validate.positive("distance_m", distance_m)
    nodes = (
        Hold("init"),
        Stretch(p.f_s_N, p.take_up_speed_m_s, p.take_up_max_m),
        Move(p.f_s_N, p.approach_speed_m_s, distance_m, name=POSITION_CONTROLLED_FROM),
        Success("done"),
        Error(),
    )
    edges = guard_edges(nodes, "error", p.safety_triggers) + (
        Edge("init", "stretch", Always()),
        Edge("stretch", POSITION_CONTROLLED_FROM, TensityIs(True), p.debounce_s),
        Edge(POSITION_CONTROLLED_FROM, "done", TravelAtLeast(distance_m)),
    )
    return SkillGraph(MOTION_ONLY, nodes, edges, initial="init")


def start_motion_only(
    task: ClipTask, params: ClipFixingParams | None = None, distance_m: float = MOVE_DISTANCE_M
) -> SkillRunner:
    """A runner of the motion-only baseline on ``task``, before its first tick."""
    p = params or ClipFixingParams()
    return SkillRunner(motion_only_graph(p, distance_m), task, p.thresholds)
