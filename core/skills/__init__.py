"""Manipulation skills: the DLO status, primitives, skill graphs and their runner.

Simulator-independent: a skill reads plain :class:`Measurement` values and emits plain
:class:`ArmCommands`; an adapter connects it to the simulated cell or a robot.
"""

from core.skills.clip_fixing import (
    CONTACT_AWARE,
    ClipFixingParams,
    clip_fixing_graph,
    start_clip_fixing,
)
from core.skills.context import TickContext
from core.skills.graph import Edge, SkillGraph, guard_edges
from core.skills.interface import ArmCommand, ArmCommands, Measurement
from core.skills.motion_only import (
    MOTION_ONLY,
    MOVE_DISTANCE_M,
    motion_only_graph,
    start_motion_only,
)
from core.skills.primitive import ManipulationPrimitive, Mirror, SkillSetpoint
from core.skills.runner import Plant, SkillRunner
from core.skills.status import (
    DloStatus,
    DloStatusEstimator,
    StatusThresholds,
    opening_force_N,
    tension_N,
)
from core.skills.task import ClipTask
from core.skills.trace import SkillTrace, Transition, contact_stages

__all__ = [
    "CONTACT_AWARE",
    "MOTION_ONLY",
    "MOVE_DISTANCE_M",
    "ArmCommand",
    "ArmCommands",
    "ClipFixingParams",
    "ClipTask",
    "DloStatus",
    "DloStatusEstimator",
    "Edge",
    "ManipulationPrimitive",
    "Measurement",
    "Mirror",
    "Plant",
    "SkillGraph",
    "SkillRunner",
    "SkillSetpoint",
    "SkillTrace",
    "StatusThresholds",
    "TickContext",
    "Transition",
    "clip_fixing_graph",
    "contact_stages",
    "guard_edges",
    "motion_only_graph",
    "opening_force_N",
    "start_clip_fixing",
    "start_motion_only",
    "tension_N",
]
